// Subcommand-style command lines: `prog <command> [--flag=value ...]`.
//
// Each command declares its own typed flags, so `prog <command> --help` lists
// exactly what that command takes, and an unknown flag, a bad value or a
// missing required flag is refused with one line naming the flag.
#ifndef VTE_UTIL_CLI_H_
#define VTE_UTIL_CLI_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace vte {

class FlagSet {
 public:
  // Registers a flag bound to `*target`, whose current value is the default.
  void String(const std::string& name, std::string* target,
              const std::string& help);
  void Int(const std::string& name, int64_t* target, const std::string& help);
  void Int(const std::string& name, int* target, const std::string& help);
  void Double(const std::string& name, double* target, const std::string& help);
  void Bool(const std::string& name, bool* target, const std::string& help);

  // Requires every named flag: Parse refuses a command line that does not
  // give it, or gives a string flag the empty value. Names are registered
  // flags, without the leading "--".
  template <typename... Names>
  void Require(const Names&... names) {
    requirements_.push_back({/*exactly_one=*/false, {std::string(names)...}});
  }
  // Requires exactly one of the named flags (given as for Require): Parse
  // refuses none and more than one.
  template <typename... Names>
  void RequireOneOf(const Names&... names) {
    requirements_.push_back({/*exactly_one=*/true, {std::string(names)...}});
  }

  // Parses `--name=value`, `--name value`, `--flag`/`--noflag` for booleans.
  // Non-flag arguments are appended to `positional` if given, else refused.
  // Then checks the requirements (Require, RequireOneOf). Returns
  // InvalidArgument naming the flag on any problem; Internal for a
  // requirement naming an unregistered flag.
  absl::Status Parse(const std::vector<std::string>& args,
                     std::vector<std::string>* positional = nullptr);

  // Whether the flag was given on the command line.
  bool WasSet(const std::string& name) const;

  // One line per flag: name, default, help.
  std::string Usage() const;

 private:
  struct Flag {
    std::string name;
    std::string help;
    std::string default_text;
    bool is_bool = false;
    bool set = false;
    std::function<absl::Status(const std::string&)> assign;
    // the bound value of a string flag, null for the other kinds
    const std::string* string_value = nullptr;
  };
  struct Requirement {
    bool exactly_one = false;  // else: all of `names`
    std::vector<std::string> names;
  };
  Flag* Find(const std::string& name);
  absl::Status CheckRequirements() const;
  std::vector<Flag> flags_;
  std::vector<Requirement> requirements_;
};

// A program made of subcommands.
class CommandLineApp {
 public:
  using Handler = std::function<int(const std::vector<std::string>& args)>;

  CommandLineApp(std::string program, std::string summary);

  // `args` passed to the handler exclude the program and the command names.
  void AddCommand(std::string name, std::string summary, Handler handler);

  // Dispatches argv; prints usage for --help/help or no command, and a one-line
  // error (exit 2) for an unknown command.
  int Run(int argc, char** argv) const;

 private:
  struct Command {
    std::string name;
    std::string summary;
    Handler handler;
  };
  std::string Usage() const;
  std::string program_;
  std::string summary_;
  std::vector<Command> commands_;
};

// Runs the common flag-parsing prologue of a command: prints `usage` plus
// the flags and returns 0 for --help; prints "<program> <command>: <error>"
// and returns 2 on a parse error; returns -1 to continue.
int ParseCommandFlags(const std::string& command_path, const std::string& usage,
                      const std::vector<std::string>& args, FlagSet& flags,
                      std::vector<std::string>* positional = nullptr);

// A command's one error line: prints "<command_path>: <message>" to stderr
// and returns `exit_code`.
int PrintCommandError(absl::string_view command_path, absl::string_view message,
                      int exit_code);

}  // namespace vte

#endif  // VTE_UTIL_CLI_H_
