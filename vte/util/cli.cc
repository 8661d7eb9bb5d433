#include "vte/util/cli.h"

#include <algorithm>
#include <cstdio>
#include <iostream>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace vte {
namespace {

bool IsHelp(const std::string& a) {
  return a == "--help" || a == "-h" || a == "help";
}

// "--a", "--a and --b", "--a, --b and --c" (`last` instead of "and").
std::string FlagList(const std::vector<std::string>& names,
                     const char* last = "and") {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i) {
    if (i > 0) {
      absl::StrAppend(&out, i + 1 == names.size() ? absl::StrCat(" ", last, " ")
                                                  : std::string(", "));
    }
    absl::StrAppend(&out, "--", names[i]);
  }
  return out;
}

}  // namespace

void FlagSet::String(const std::string& name, std::string* target,
                     const std::string& help) {
  flags_.push_back({name, help, absl::StrCat("\"", *target, "\""), false, false,
                    [target](const std::string& v) {
                      *target = v;
                      return absl::OkStatus();
                    },
                    target});
}

void FlagSet::Int(const std::string& name, int64_t* target,
                  const std::string& help) {
  flags_.push_back({name, help, absl::StrCat(*target), false, false,
                    [target, name](const std::string& v) {
                      int64_t x;
                      if (!absl::SimpleAtoi(v, &x)) {
                        return absl::InvalidArgumentError(absl::StrCat(
                            "--", name, ": '", v, "' is not an integer"));
                      }
                      *target = x;
                      return absl::OkStatus();
                    }});
}

void FlagSet::Int(const std::string& name, int* target,
                  const std::string& help) {
  flags_.push_back({name, help, absl::StrCat(*target), false, false,
                    [target, name](const std::string& v) {
                      int x;
                      if (!absl::SimpleAtoi(v, &x)) {
                        return absl::InvalidArgumentError(absl::StrCat(
                            "--", name, ": '", v, "' is not an integer"));
                      }
                      *target = x;
                      return absl::OkStatus();
                    }});
}

void FlagSet::Double(const std::string& name, double* target,
                     const std::string& help) {
  flags_.push_back({name, help, absl::StrCat(*target), false, false,
                    [target, name](const std::string& v) {
                      double x;
                      if (!absl::SimpleAtod(v, &x)) {
                        return absl::InvalidArgumentError(absl::StrCat(
                            "--", name, ": '", v, "' is not a number"));
                      }
                      *target = x;
                      return absl::OkStatus();
                    }});
}

void FlagSet::Bool(const std::string& name, bool* target,
                   const std::string& help) {
  flags_.push_back({name, help, *target ? "true" : "false", true, false,
                    [target, name](const std::string& v) {
                      if (v == "true" || v == "1" || v == "yes") {
                        *target = true;
                      } else if (v == "false" || v == "0" || v == "no") {
                        *target = false;
                      } else {
                        return absl::InvalidArgumentError(absl::StrCat(
                            "--", name, ": '", v, "' is not a boolean"));
                      }
                      return absl::OkStatus();
                    }});
}

FlagSet::Flag* FlagSet::Find(const std::string& name) {
  for (Flag& f : flags_) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

bool FlagSet::WasSet(const std::string& name) const {
  for (const Flag& f : flags_) {
    if (f.name == name) return f.set;
  }
  return false;
}

absl::Status FlagSet::Parse(const std::vector<std::string>& args,
                            std::vector<std::string>* positional) {
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a.rfind("--", 0) != 0 || a == "--") {
      if (positional == nullptr) {
        return absl::InvalidArgumentError(
            absl::StrCat("unexpected argument '", a, "'"));
      }
      positional->push_back(a);
      continue;
    }
    std::string name = a.substr(2);
    std::string value;
    bool has_value = false;
    if (auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      has_value = true;
    }
    Flag* f = Find(name);
    if (f == nullptr && !has_value && name.rfind("no", 0) == 0) {
      Flag* negated = Find(name.substr(2));
      if (negated != nullptr && negated->is_bool) {
        negated->set = true;
        if (auto s = negated->assign("false"); !s.ok()) return s;
        continue;
      }
    }
    if (f == nullptr) {
      return absl::InvalidArgumentError(absl::StrCat("unknown flag --", name));
    }
    if (!has_value) {
      if (f->is_bool) {
        value = "true";
      } else if (i + 1 < args.size()) {
        value = args[++i];
      } else {
        return absl::InvalidArgumentError(
            absl::StrCat("--", name, " needs a value"));
      }
    }
    f->set = true;
    if (auto s = f->assign(value); !s.ok()) return s;
  }
  return CheckRequirements();
}

absl::Status FlagSet::CheckRequirements() const {
  for (const Requirement& r : requirements_) {
    std::vector<std::string> given, missing;
    for (const std::string& name : r.names) {
      auto f = std::find_if(flags_.begin(), flags_.end(),
                            [&](const Flag& g) { return g.name == name; });
      if (f == flags_.end()) {
        return absl::InternalError(
            absl::StrCat("required flag --", name, " is not registered"));
      }
      const bool present =
          f->set && (f->string_value == nullptr || !f->string_value->empty());
      (present ? given : missing).push_back(name);
    }
    if (!r.exactly_one && !missing.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat(FlagList(missing),
                       missing.size() == 1 ? " is required" : " are required"));
    }
    if (r.exactly_one && given.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat("one of ", FlagList(r.names, "or"), " is required"));
    }
    if (r.exactly_one && given.size() > 1) {
      return absl::InvalidArgumentError(absl::StrCat(
          "only one of ", FlagList(r.names, "or"), " may be given"));
    }
  }
  return absl::OkStatus();
}

std::string FlagSet::Usage() const {
  std::string out;
  for (const Flag& f : flags_) {
    absl::StrAppendFormat(&out, "  --%-22s %s (default %s)\n", f.name, f.help,
                          f.default_text);
  }
  return out;
}

CommandLineApp::CommandLineApp(std::string program, std::string summary)
    : program_(std::move(program)), summary_(std::move(summary)) {}

void CommandLineApp::AddCommand(std::string name, std::string summary,
                                Handler handler) {
  commands_.push_back(
      {std::move(name), std::move(summary), std::move(handler)});
}

std::string CommandLineApp::Usage() const {
  std::string out =
      absl::StrCat(program_, ": ", summary_, "\n\nusage: ", program_,
                   " <command> [flags]   (", program_,
                   " <command> --help for its flags)\n\ncommands:\n");
  for (const Command& c : commands_) {
    absl::StrAppendFormat(&out, "  %-16s %s\n", c.name, c.summary);
  }
  return out;
}

int CommandLineApp::Run(int argc, char** argv) const {
  if (argc < 2 || IsHelp(argv[1])) {
    std::cout << Usage();
    return argc < 2 ? 2 : 0;
  }
  const std::string name = argv[1];
  for (const Command& c : commands_) {
    if (c.name == name) {
      std::vector<std::string> args(argv + 2, argv + argc);
      return c.handler(args);
    }
  }
  std::cerr << program_ << ": unknown command '" << name << "' (try "
            << program_ << " --help)\n";
  return 2;
}

int ParseCommandFlags(const std::string& command_path, const std::string& usage,
                      const std::vector<std::string>& args, FlagSet& flags,
                      std::vector<std::string>* positional) {
  for (const std::string& a : args) {
    if (a == "--help" || a == "-h") {
      std::cout << "usage: " << command_path << " " << usage << "\n\nflags:\n"
                << flags.Usage();
      return 0;
    }
  }
  if (auto s = flags.Parse(args, positional); !s.ok()) {
    return PrintCommandError(command_path, s.message(), 2);
  }
  return -1;
}

int PrintCommandError(absl::string_view command_path, absl::string_view message,
                      int exit_code) {
  std::cerr << command_path << ": " << message << "\n";
  return exit_code;
}

}  // namespace vte
