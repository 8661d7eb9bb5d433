// The vte-trainer subcommands; each takes the arguments after its name and
// returns the process exit code.
#ifndef VTE_TRAINER_COMMANDS_H_
#define VTE_TRAINER_COMMANDS_H_

#include <string>
#include <vector>

namespace vte::trainer {

using Args = std::vector<std::string>;

int EnvInfo(const Args& args);
int DatasetInfo(const Args& args);
int Import(const Args& args);
int Sac(const Args& args);
int PickLevels(const Args& args);
int Collect(const Args& args);
int Love(const Args& args);
int Vte(const Args& args);
int Heads(const Args& args);
int Gcpc(const Args& args);
int Pipeline(const Args& args);
int Eval(const Args& args);
int IqLearn(const Args& args);
int IqLearnExport(const Args& args);
int IqSelect(const Args& args);
int ImitationEval(const Args& args);
int ImitationSummary(const Args& args);
int BcPolicy(const Args& args);
int PerturbationStudy(const Args& args);
int Index(const Args& args);
int OodEval(const Args& args);
int UntrainedBundle(const Args& args);
int Milestone(const Args& args);

}  // namespace vte::trainer

#endif  // VTE_TRAINER_COMMANDS_H_
