// The MJCF files under vte/env/assets/, compiled into the library by CMake
// (see vte/env/CMakeLists.txt and embed_assets.cmake).
#ifndef VTE_ENV_EMBEDDED_ASSETS_H_
#define VTE_ENV_EMBEDDED_ASSETS_H_

#include "absl/strings/string_view.h"
#include "absl/types/span.h"

namespace vte {

struct EmbeddedAsset {
  absl::string_view name;      // file name, e.g. "hopper.xml"
  absl::string_view contents;  // the file's bytes
};

absl::Span<const EmbeddedAsset> EmbeddedAssets();

}  // namespace vte

#endif  // VTE_ENV_EMBEDDED_ASSETS_H_
