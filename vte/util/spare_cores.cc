#include "vte/util/spare_cores.h"

#include <atomic>
#include <exception>
#include <future>

namespace vte {
namespace {

std::atomic<int> enabled{0};
std::atomic<int> held{0};  // busy computations plus leases

// One more core if fewer than the enabled ones are held.
bool TryTake() {
  int now = held.load();
  while (now < enabled.load()) {
    if (held.compare_exchange_weak(now, now + 1)) return true;
  }
  return false;
}

}  // namespace

void SpareCores::Enable(int cores) { enabled.store(cores > 0 ? cores : 0); }

SpareCores::Busy::Busy() { held.fetch_add(1); }
SpareCores::Busy::~Busy() { held.fetch_sub(1); }

void SpareCores::RunConcurrently(const std::function<void()>& branch,
                                 const std::function<void()>& rest) {
  if (!TryTake()) {
    branch();
    rest();
    return;
  }
  std::future<void> done = std::async(std::launch::async, branch);
  std::exception_ptr failed;
  try {
    rest();
  } catch (...) {
    failed = std::current_exception();
  }
  try {
    done.get();  // rethrows the branch's exception
  } catch (...) {
    if (!failed) failed = std::current_exception();
  }
  held.fetch_sub(1);
  if (failed) std::rethrow_exception(failed);
}

}  // namespace vte
