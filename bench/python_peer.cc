#include "bench/python_peer.h"

#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "vte/util/child_process.h"

namespace vte {

absl::StatusOr<std::map<std::pair<std::string, int>, double>> RunPythonPeer(
    const std::string& algo, const std::vector<PeerCase>& cases,
    const std::string& clock) {
  std::vector<std::string> specs;
  for (const PeerCase& c : cases) {
    specs.push_back(
        absl::StrCat(c.env, ":", c.obs_dim, ":", c.act_dim, ":", c.batch));
  }
  const std::string log =
      absl::StrCat("/tmp/vte_python_peer.", getpid(), ".log");
  auto child = ChildProcess::Spawn(
      {"/usr/bin/python3",
       absl::StrCat(VTE_SOURCE_ROOT, "/bench/off_policy_pytorch_peer.py"),
       "--algo", algo, "--clock", clock, "--cases", absl::StrJoin(specs, ",")},
      {log, log});
  if (!child.ok()) return child.status();
  auto code = (*child)->Wait(absl::Minutes(30));
  std::ifstream in(log);
  std::stringstream text;
  text << in.rdbuf();
  unlink(log.c_str());
  if (!code.ok()) return code.status();
  if (*code != 0) {
    std::string tail = text.str();
    if (tail.size() > 300) tail = tail.substr(tail.size() - 300);
    return absl::UnavailableError(
        absl::StrCat("the PyTorch peer did not run (exit ", *code,
                     "; it needs Debian's python3-torch): ", tail));
  }
  std::map<std::pair<std::string, int>, double> rates;
  std::string word, env;
  int batch = 0;
  double rate = 0.0;
  while (text >> word) {
    if (word == "peer" && text >> env >> batch >> rate)
      rates[{env, batch}] = rate;
  }
  return rates;
}

namespace {
double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}
}  // namespace

PeerComparison CompareWithPeer(const std::string& algo, const PeerCase& c,
                               const std::string& clock, int rounds,
                               const std::function<double()>& measure_ours) {
  PeerComparison out;
  std::vector<double> ours, peer;
  for (int r = 0; r < std::max(1, rounds); ++r) {
    ours.push_back(measure_ours());
    if (rounds <= 0 || !out.why.empty()) continue;
    auto rates = RunPythonPeer(algo, {c}, clock);
    if (!rates.ok()) {
      out.why = std::string(rates.status().message());
    } else if (auto it = rates->find({c.env, c.batch}); it != rates->end()) {
      peer.push_back(it->second);
    } else {
      out.why = "the peer printed no figure for " + c.env;
    }
  }
  out.ours = Median(ours);
  out.peer = out.why.empty() ? Median(peer) : 0.0;
  return out;
}

std::string PeerCells(const PeerComparison& c, bool with_peer, double goal) {
  if (!with_peer) return "not run | - |";
  if (c.peer <= 0.0) return "unavailable | - |";
  std::string ratio = absl::StrFormat("%.2fx", c.ours / c.peer);
  if (goal > 0) absl::StrAppend(&ratio, absl::StrFormat(" (goal %.1fx)", goal));
  return absl::StrFormat("%.1f | %s |", c.peer, ratio);
}

}  // namespace vte
