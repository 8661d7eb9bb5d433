// Generated sections of a markdown report (docs/results.md): the text
// between "<!-- key: begin -->" and "<!-- key: end -->" belongs to the tool
// that writes `key`; everything around it is prose that tool never touches.
#ifndef VTE_REPORT_REPORT_SECTION_H_
#define VTE_REPORT_REPORT_SECTION_H_

#include <string>

#include "absl/status/status.h"

namespace vte {

// Replaces the marked section `key` of the file `report` with `body`, or
// appends it marked if absent (creating the file if needed). Written
// atomically.
absl::Status ReplaceReportSection(const std::string& report,
                                  const std::string& key,
                                  const std::string& body);

}  // namespace vte

#endif  // VTE_REPORT_REPORT_SECTION_H_
