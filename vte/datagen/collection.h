// Level policies and dataset collection: load a shipped SAC actor with its
// manifest, pick level actors from a SAC run's evaluation log, and roll out
// each level's stochastic policy into a trajectory dataset, keeping an
// episode only if its return lies in the level's band.
#ifndef VTE_DATAGEN_COLLECTION_H_
#define VTE_DATAGEN_COLLECTION_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/v1/policy_manifest.pb.h"

namespace vte {

// A level: a policy folder (manifest.pbtxt + actor.pt) under a name.
struct LevelPolicy {
  std::string name;
  std::string dir;
  vte::v1::PolicyManifest manifest;
};

// Reads dir/manifest.pbtxt and checks dir/actor.pt against its digest.
absl::StatusOr<LevelPolicy> ReadLevelPolicy(const std::string& name,
                                            const std::string& dir);

// The policies of `levels` (level name -> policy folder), in that order;
// with a non-empty `env`, each must be of that task. Errors name the level
// (and for a task mismatch the folder).
absl::StatusOr<std::vector<LevelPolicy>> ReadLevelPolicies(
    const std::vector<std::pair<std::string, std::string>>& levels,
    const std::string& env);

struct CollectOptions {
  int train_episodes = 300;  // per level, split 0
  int demo_episodes = 10;    // per level, split 1 (held-out demonstrations)
  uint64_t seed = 0;
  int num_envs = 10;
  // Give up on a level after this many rollouts (acceptance too low).
  int max_attempts_per_level = 20000;
  bool progress = true;
  std::string creator;  // command line for provenance
};

// Rolls out every level in order; deterministic given (seed, num_envs).
absl::StatusOr<TrajectoryDataset> CollectLevels(
    const std::vector<LevelPolicy>& levels, const CollectOptions& options);

struct PickOptions {
  // SAC runs (eval.csv + actors/) whose evaluated actors are the
  // candidates: runs of one task and network widths, e.g. a run, a re-run of
  // its first steps evaluated more often, and a run of another seed; a step
  // that several runs of one seed logged is taken from the first of them.
  std::vector<std::string> run_dirs;
  std::vector<std::pair<std::string, double>>
      targets;               // level -> target return
  int sample_episodes = 20;  // stochastic episodes to measure each candidate
  int candidates = 3;        // closest evaluation rows re-measured per level
  uint64_t seed = 0;
  double max_band_fraction = 0.15;  // band half-width at most this x return
  double min_band_fraction = 0.04;
  // Empty: each band is centred on the picked actor's measured mean, its
  // half-width the measured std (clamped by the fractions above). Else one
  // half-width per target: the band is target +- that, whatever the actor
  // measured (a narrow band makes a level's episodes as tight as the
  // paper's, at the cost of acceptance).
  // A candidate is then scored by the chance (Gaussian on its measured
  // mean and std) that a sampled episode lands in the band, plus
  // det_weight x the same for a deterministic one; std_weight is unused.
  std::vector<double> band_half_widths;
  // Score of a candidate: |sampled mean - target| + std_weight x sampled
  // std. 0 picks the closest mean; 1 also prefers consistent policies (an
  // unstable checkpoint whose mean is near the target only on average makes
  // a level whose episodes mostly fall outside its band).
  double std_weight = 0.0;
  // Adds det_weight x (|deterministic mean - sampled mean| + deterministic
  // std). The imitation protocol evaluates deterministic policies against
  // demonstrations made with sampled actions, so a level must behave the
  // same both ways: an actor that flips over under its mean action (with a
  // sampled mean near the target only on average) makes a level no
  // deterministic policy can imitate. 0 ignores the deterministic returns.
  double det_weight = 0.0;
};

// Chooses, for each target, the evaluated actor with the best score (see
// std_weight and det_weight; re-measured over `sample_episodes`, sampled
// and deterministic, the logged evaluations ranking the `candidates`
// re-measured), sets disjoint bands
// around the measured returns, and writes out_dir/<level>/{actor.pt,
// manifest.pbtxt}. Returns the manifests.
absl::StatusOr<std::vector<vte::v1::PolicyManifest>> PickLevels(
    const PickOptions& options, const std::string& out_dir);

// The table pick-levels prints: level, target, step, deterministic and
// sampled returns, band.
std::string FormatPickedLevels(
    const std::vector<vte::v1::PolicyManifest>& picked);

}  // namespace vte

#endif  // VTE_DATAGEN_COLLECTION_H_
