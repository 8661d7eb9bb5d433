// The vte-client subcommands; each takes the arguments after its name and
// returns the process exit code (0 ok, 1 failed, 2 bad usage).
#ifndef VTE_CLIENT_COMMANDS_H_
#define VTE_CLIENT_COMMANDS_H_

#include <string>
#include <vector>

namespace vte::client_cli {

using Args = std::vector<std::string>;

int Rollout(const Args& args);
int Embed(const Args& args);
int Classify(const Args& args);
int PredictReturn(const Args& args);
int Models(const Args& args);
int Health(const Args& args);
int Reload(const Args& args);
int Bench(const Args& args);
int Search(const Args& args);

}  // namespace vte::client_cli

#endif  // VTE_CLIENT_COMMANDS_H_
