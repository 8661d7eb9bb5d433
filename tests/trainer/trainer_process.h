// Runs the vte-trainer binary of the build (VTE_TRAINER_BINARY) the way a
// user runs it, capturing what it prints.
#ifndef VTE_TESTS_TRAINER_TRAINER_PROCESS_H_
#define VTE_TESTS_TRAINER_TRAINER_PROCESS_H_

#include <sys/wait.h>

#include <cstdio>
#include <string>

#include "absl/strings/str_cat.h"

namespace vte::testing {

struct TrainerOutcome {
  int rc = -1;         // exit code, -1 if it did not exit normally
  std::string output;  // stdout, and stderr unless dropped
};

// `vte-trainer <args>` through the shell (one OpenBLAS thread); with
// `with_stderr` false only stdout is captured.
inline TrainerOutcome RunTrainer(const std::string& args,
                                 bool with_stderr = true) {
  TrainerOutcome r;
  const std::string cmd =
      absl::StrCat("OPENBLAS_NUM_THREADS=1 ", VTE_TRAINER_BINARY, " ", args,
                   with_stderr ? " 2>&1" : " 2>/dev/null");
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int status = pclose(p);
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace vte::testing

#endif  // VTE_TESTS_TRAINER_TRAINER_PROCESS_H_
