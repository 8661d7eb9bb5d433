// The paper's published figures, read from configs/paper_numbers.pbtxt (the
// one copy in the project; vte.v1.PaperNumbers). The reports and
// pick-levels look figures up here instead of keeping their own.
//
// Thread safety: the functions are pure; a read PaperNumbers is immutable.
#ifndef VTE_REPORT_PAPER_NUMBERS_H_
#define VTE_REPORT_PAPER_NUMBERS_H_

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "vte/v1/paper_numbers.pb.h"

namespace vte {

// The default path, relative to the repository root the tools run from.
inline constexpr char kPaperNumbersPath[] = "configs/paper_numbers.pbtxt";

// Reads and checks the file: every env_id once, at most three level returns
// (low, medium, expert), each method once per env. Errors name the file and
// the entry.
absl::StatusOr<vte::v1::PaperNumbers> ReadPaperNumbers(
    const std::string& path = kPaperNumbersPath);

// The figures for a canonical env id, or nullptr.
const vte::v1::PaperEnvNumbers* PaperFiguresFor(
    const vte::v1::PaperNumbers& numbers, absl::string_view env_id);

// A method's figures on an environment, or nullptr.
const vte::v1::PaperMethodNumbers* PaperFiguresFor(
    const vte::v1::PaperEnvNumbers& env, absl::string_view method);

}  // namespace vte

#endif  // VTE_REPORT_PAPER_NUMBERS_H_
