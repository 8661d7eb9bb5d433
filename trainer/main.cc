// vte-trainer: offline training of the SAC data policies, the skill extractor,
// VTE, the downstream heads and the conditional policy, and the tools around
// them (datasets, evaluation, reports).
#include "trainer/commands.h"
#include "vte/util/cli.h"
#include "vte/util/malloc_tuning.h"

int main(int argc, char** argv) {
  // every training loop reallocates the same tensors each step; glibc's
  // defaults would return them to the kernel and fault them back in
  // (SAC updates 2.5x slower, bench/sac_bench --default_malloc)
  vte::KeepFreedMemoryForReuse();
  vte::CommandLineApp app("vte-trainer",
                          "train and evaluate trajectory-embedding models");
  app.AddCommand("env-info",
                 "print an environment's dimensions and a random episode",
                 vte::trainer::EnvInfo);
  app.AddCommand("dataset-info", "summarise a trajectory dataset per level",
                 vte::trainer::DatasetInfo);
  app.AddCommand("import",
                 "convert D4RL or Minari files into a trajectory dataset",
                 vte::trainer::Import);
  app.AddCommand("sac", "train a Soft Actor-Critic data policy (resumable)",
                 vte::trainer::Sac);
  app.AddCommand("pick-levels",
                 "choose low/medium/expert actors from a SAC run",
                 vte::trainer::PickLevels);
  app.AddCommand("collect", "roll out the level policies into an HDF5 dataset",
                 vte::trainer::Collect);
  app.AddCommand("love", "train the LOVE skill extractor (resumable)",
                 vte::trainer::Love);
  app.AddCommand("vte",
                 "train the VTE encoder or the VTE-MLP baseline (resumable)",
                 vte::trainer::Vte);
  app.AddCommand("gcpc",
                 "train the GCPC (or, --no-return, GCPC-NR) baseline and its "
                 "policy (resumable)",
                 vte::trainer::Gcpc);
  app.AddCommand("heads", "train and test the classification and return heads",
                 vte::trainer::Heads);
  app.AddCommand("pipeline",
                 "love, vte and heads on a dataset, then export the bundle",
                 vte::trainer::Pipeline);
  app.AddCommand("eval",
                 "evaluate an env's bundles and write its results section",
                 vte::trainer::Eval);
  app.AddCommand("iq-learn",
                 "train the conditional IQ-Learn policy (resumable)",
                 vte::trainer::IqLearn);
  app.AddCommand("iq-learn-export",
                 "write a bundle version with an iq-learn run's policy",
                 vte::trainer::IqLearnExport);
  app.AddCommand("iq-select",
                 "choose an iq-learn run's actor on validation "
                 "demonstrations (training episodes, never the test ones)",
                 vte::trainer::IqSelect);
  app.AddCommand("imitation-eval",
                 "imitation error of a bundle's or a run's policy on the "
                 "held-out demonstrations",
                 vte::trainer::ImitationEval);
  app.AddCommand("imitation-summary",
                 "the imitation tables of docs/results.md from the recorded "
                 "imitation-eval runs",
                 vte::trainer::ImitationSummary);
  app.AddCommand("bc-policy",
                 "write a bundle version whose Act is behaviour-cloned on "
                 "its frozen embeddings",
                 vte::trainer::BcPolicy);
  app.AddCommand("perturbation-study",
                 "what shifting one embedding dimension does to the served "
                 "policy (return, speed, torso pitch)",
                 vte::trainer::PerturbationStudy);
  app.AddCommand("index",
                 "add a similar-trajectory search index of a dataset to a "
                 "bundle",
                 vte::trainer::Index);
  app.AddCommand("ood-eval",
                 "measure (and calibrate) a bundle's out-of-distribution "
                 "score",
                 vte::trainer::OodEval);
  app.AddCommand("untrained-bundle",
                 "export a freshly initialised bundle (tiny, or a pipeline "
                 "config's sizes) that vte-server loads like a trained one",
                 vte::trainer::UntrainedBundle);
  app.AddCommand("milestone",
                 "save, restore or list the training milestones committed to "
                 "the tree (sac, iq, pipeline)",
                 vte::trainer::Milestone);
  return app.Run(argc, argv);
}
