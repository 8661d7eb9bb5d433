// The message of the exception in flight, for turning what c10d and Gloo
// throw into absl::Status at this library's boundary. Call only inside a
// catch block.
#ifndef VTE_DIST_EXCEPTION_MESSAGE_H_
#define VTE_DIST_EXCEPTION_MESSAGE_H_

#include <c10/util/Exception.h>

#include <exception>
#include <string>

namespace vte::dist_internal {

inline std::string CurrentExceptionMessage() {
  try {
    throw;
  } catch (const c10::Error& e) {
    return e.what_without_backtrace();
  } catch (const std::exception& e) {
    return e.what();
  } catch (...) {
    return "unknown exception";
  }
}

}  // namespace vte::dist_internal

#endif  // VTE_DIST_EXCEPTION_MESSAGE_H_
