#include "vte/report/report_section.h"

#include "absl/strings/str_cat.h"
#include "vte/util/file_util.h"

namespace vte {

absl::Status ReplaceReportSection(const std::string& report,
                                  const std::string& key,
                                  const std::string& body) {
  const std::string begin = absl::StrCat("<!-- ", key, ": begin -->");
  const std::string end = absl::StrCat("<!-- ", key, ": end -->");
  std::string text;
  if (auto old = ReadFile(report); old.ok()) text = *old;
  const std::string block = absl::StrCat(begin, "\n", body, end);
  const size_t b = text.find(begin);
  const size_t e = b == std::string::npos ? b : text.find(end, b);
  if (b != std::string::npos && e != std::string::npos) {
    text.replace(b, e + end.size() - b, block);
  } else {
    if (!text.empty() && text.back() != '\n') text += "\n";
    absl::StrAppend(&text, "\n", block, "\n");
  }
  return WriteFileAtomically(report, text);
}

}  // namespace vte
