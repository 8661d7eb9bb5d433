// Runs bench/off_policy_pytorch_peer.py (the plain PyTorch peer of an
// off-policy update) as a child process and reads its figures, so that a
// benchmark prints its own rate beside the peer's from the same run.
#ifndef VTE_BENCH_PYTHON_PEER_H_
#define VTE_BENCH_PYTHON_PEER_H_

#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"

namespace vte {

struct PeerCase {
  std::string env;
  int obs_dim = 0;
  int act_dim = 0;
  int batch = 0;
};

// Updates per second of the peer for each case, keyed by (env, batch).
// `algo` is "sac" or "iq"; `clock` "wall" or "cpu" (the calling thread's
// CPU time, as the IQ-Learn benchmark measures). Unavailable, with the peer's
// last words, when it cannot run (no /usr/bin/python3 or no python3-torch).
absl::StatusOr<std::map<std::pair<std::string, int>, double>> RunPythonPeer(
    const std::string& algo, const std::vector<PeerCase>& cases,
    const std::string& clock = "wall");

// Ours beside the peer on one case: `rounds` times our measurement (updates
// per second) then a peer process, so that a slow spell of the machine hits
// both; the medians of each.
struct PeerComparison {
  double ours = 0.0;
  double peer = 0.0;  // 0 when the peer did not run (`why` says why)
  std::string why;
};
PeerComparison CompareWithPeer(const std::string& algo, const PeerCase& c,
                               const std::string& clock, int rounds,
                               const std::function<double()>& measure_ours);

// The table's last two cells, "| <peer updates/s> | <ratio>x (goal G)x |"
// (no goal when `goal` is 0; "not run" / "unavailable" without a peer).
std::string PeerCells(const PeerComparison& c, bool with_peer, double goal);

}  // namespace vte

#endif  // VTE_BENCH_PYTHON_PEER_H_
