// Facts about this build, for provenance records.
#ifndef VTE_UTIL_BUILD_INFO_H_
#define VTE_UTIL_BUILD_INFO_H_

#include <string>

namespace vte {

// `git describe --always --dirty` of the source tree at configure time.
std::string GitCommit();
// Current UTC time as ISO-8601, e.g. "2026-12-14T05:40:00Z".
std::string UtcNowIso8601();
// argv joined with spaces.
std::string JoinCommandLine(int argc, char** argv);

}  // namespace vte

#endif  // VTE_UTIL_BUILD_INFO_H_
