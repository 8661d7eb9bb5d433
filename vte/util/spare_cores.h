// Cores that one computation may borrow for an independent branch of its own
// work while the process has nothing else to run on them: the serving pool
// lends them, so a lone Embed uses both cores of this machine and a busy
// server still runs one computation per core. Off unless a program enables
// it, so trainers and benchmarks never run more threads than they set.
//
// Each running computation holds a core (Busy); TryBorrow grants a lease
// while fewer than the enabled cores are held or leased.
//
// Thread-safe. Errors: RunConcurrently rethrows what a branch threw.
#ifndef VTE_UTIL_SPARE_CORES_H_
#define VTE_UTIL_SPARE_CORES_H_

#include <functional>

namespace vte {

class SpareCores {
 public:
  // The cores computations may use in all (0, the default: no lending).
  static void Enable(int cores);

  // Held by a running computation (a serving worker's call).
  class Busy {
   public:
    Busy();
    ~Busy();
    Busy(const Busy&) = delete;
    Busy& operator=(const Busy&) = delete;
  };

  // Runs `branch` on another thread while the caller runs `rest` when a core
  // is free, else both on the caller's thread, one after the other; returns
  // when both are done. The two must not depend on each other.
  static void RunConcurrently(const std::function<void()>& branch,
                              const std::function<void()>& rest);
};

}  // namespace vte

#endif  // VTE_UTIL_SPARE_CORES_H_
