// serving_bench: latency and throughput of vte-server's Act and Embed beside
// a bare gRPC echo server (bench/echo_server.cc, the floor) in the same run,
// plus the in-process forward cost of the same bundle (no gRPC).
//
// The servers run as their own processes on ephemeral loopback ports: the
// echo server; the echo answering from a worker thread (what handing a call
// to a worker pool costs by itself); vte-server with batching off; the same
// with dynamic batching on; and, with --compare_binary, another vte-server
// build with batching off (before / after a change, in the same run). The
// load is vte/client/load_generator.h's closed loop (C calls always
// outstanding). For every (rpc, concurrency) the servers are measured in
// alternation, --rounds windows each, so that drift in the load of the
// shared machine affects them alike. Each server's CPU time (/proc) and this
// client's are read at the edges of every measured window and reported per
// call, a figure other jobs on the machine hardly move; vte-server's own
// histograms (queue wait, forward pass, request) are scraped at the same
// moments to split its time into stages.
//
// Model: the first model of <--models>/models.pbtxt with a version folder
// (the shipped bundles), else an untrained bundle made by
// `vte-trainer untrained-bundle` (tiny, or a pipeline config's real sizes
// with --untrained_config). Trajectory: the first episode of data/<env>.h5 with
// at least --steps steps, else seeded random values of the bundle's dims.
//
//   serving_bench [--duration=5] [--embed_duration=10] [--rounds=2]
//                 [--concurrency=1,8,64] [--dataset=data/halfcheetah.h5]
//                 [--untrained_config=configs/pipeline_halfcheetah.pbtxt]
//                 [--compare_binary=/path/to/old/vte-server]
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "absl/time/clock.h"
#include "bench/metrics_scrape.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/client/load_generator.h"
#include "vte/client/vte_client.h"
#include "vte/data/trajectory_dataset.h"
#include "vte/nn/compute_threads.h"
#include "vte/serving/servable.h"
#include "vte/util/child_process.h"
#include "vte/util/cli.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"
#include "vte/util/random.h"
#include "vte/util/status_macros.h"
#include "vte/v1/model_manifest.pb.h"
#include "vte/v1/model_repository_config.pb.h"

namespace vte::bench {
namespace {

namespace fs = std::filesystem;

// A server's stdout and stderr, appended to one log.
ChildProcess::Output LogTo(const std::string& path) {
  return {.stdout_path = path, .stderr_path = path, .append = true};
}

// The 1-minute load average (/proc/loadavg), or -1.
double LoadAverage1() {
  std::ifstream f("/proc/loadavg");
  double load = -1;
  if (!(f >> load)) return -1;
  return load;
}

struct Config {
  // measured seconds per (rpc, concurrency, server), split over `rounds`
  // windows, each after its own unmeasured warm-up under the same load
  double duration = 5.0, embed_duration = 10.0;
  double warmup = 0.5, embed_warmup = 2.0;
  int rounds = 2;
  std::string concurrency = "1,8,64";
  std::string rpcs = "act,embed";
  std::string models = std::string(VTE_SOURCE_ROOT) + "/models";
  std::string model;    // default: the first one with a version
  std::string dataset;  // default: <source>/data/<env>.h5
  std::string untrained_config;
  int steps = 1000;  // per Embed trajectory
  int64_t seed = 1;
  int forward_reps = 2000;  // in-process Act calls (Embed: a tenth)
  int worker_threads = 2;
  int torch_threads = 1;  // in every process
  int max_batch_size = 64;
  int64_t max_queue_delay_micros = 0;
  std::string work_dir;
  std::string server_binary = VTE_SERVER_BINARY;
  std::string echo_binary = VTE_ECHO_SERVER_BINARY;
  std::string trainer_binary = VTE_TRAINER_BINARY;
  std::string compare_binary;
  std::string compare_label = "vte-server baseline";
};

double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

double ProcessCpuSeconds() {
  rusage u;
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + 1e-6 * u.ru_utime.tv_usec + u.ru_stime.tv_sec +
         1e-6 * u.ru_stime.tv_usec;
}

absl::StatusOr<std::vector<int>> ParseInts(const std::string& text) {
  std::vector<int> out;
  for (absl::string_view s : absl::StrSplit(text, ',', absl::SkipEmpty())) {
    int v = 0;
    if (!absl::SimpleAtoi(s, &v) || v < 1)
      return absl::InvalidArgumentError(absl::StrCat("not a count: ", s));
    out.push_back(v);
  }
  if (out.empty()) return absl::InvalidArgumentError("empty list");
  return out;
}

// --- the model -------------------------------------------------------------

struct Model {
  std::string name;
  std::string version_dir;
  std::string origin;  // for the report
  std::string env;     // short name, e.g. "halfcheetah"
  std::unique_ptr<Bundle> bundle;
};

// The highest numeric version folder of `base` holding a manifest, or "".
std::string LatestVersionDir(const fs::path& base) {
  std::error_code ec;
  int64_t best = 0;
  std::string dir;
  for (const auto& e : fs::directory_iterator(base, ec)) {
    int64_t v = 0;
    if (!e.is_directory() ||
        !absl::SimpleAtoi(e.path().filename().string(), &v))
      continue;
    if (v > best && fs::exists(e.path() / "manifest.pbtxt")) {
      best = v;
      dir = e.path().string();
    }
  }
  return dir;
}

absl::StatusOr<Model> FindModel(const Config& c) {
  Model m;
  const std::string list = c.models + "/models.pbtxt";
  if (fs::exists(list)) {
    VTE_ASSIGN_OR_RETURN(auto repo,
                         ReadTextProto<v1::ModelRepositoryConfig>(list));
    for (const auto& entry : repo.models()) {
      if (!c.model.empty() && entry.name() != c.model) continue;
      fs::path base = entry.base_path().empty() ? fs::path(entry.name())
                                                : fs::path(entry.base_path());
      if (base.is_relative()) base = fs::path(c.models) / base;
      std::string dir = LatestVersionDir(base);
      if (dir.empty()) continue;
      m.name = entry.name();
      m.version_dir = dir;
      m.origin = absl::StrCat("shipped bundle ", dir);
      break;
    }
  }
  if (m.version_dir.empty()) {
    // untrained-bundle names the model after the env
    const std::string env = c.model.empty() ? "halfcheetah" : c.model;
    const std::string out = c.work_dir + "/untrained";
    std::vector<std::string> argv = {
        c.trainer_binary, "untrained-bundle",  "--out", out, "--version", "1",
        "--seed",         absl::StrCat(c.seed)};
    if (c.untrained_config.empty()) {
      argv.insert(argv.end(), {"--env", env});
    } else {
      // relative to the working directory, else to the source tree
      std::string config = c.untrained_config;
      if (!fs::exists(config) && fs::path(config).is_relative())
        config = absl::StrCat(VTE_SOURCE_ROOT, "/", config);
      argv.insert(argv.end(), {"--config", config});
    }
    VTE_ASSIGN_OR_RETURN(
        int rc, RunToCompletion(argv, LogTo(c.work_dir + "/untrained.log"),
                                absl::Minutes(5)));
    if (rc != 0) {
      return absl::InternalError(
          absl::StrCat("vte-trainer untrained-bundle failed (", rc, "), see ",
                       c.work_dir, "/untrained.log"));
    }
    for (const auto& e : fs::directory_iterator(out)) {
      if (!e.is_directory()) continue;
      std::string dir = LatestVersionDir(e.path());
      if (dir.empty()) continue;
      m.name = e.path().filename().string();
      m.version_dir = dir;
      m.origin = c.untrained_config.empty()
                     ? "untrained tiny bundle (vte-trainer untrained-bundle "
                       "--env)"
                     : absl::StrCat("untrained bundle of ", c.untrained_config);
      break;
    }
    if (m.version_dir.empty())
      return absl::InternalError(
          "vte-trainer untrained-bundle wrote no bundle");
  }
  const absl::Time t0 = absl::Now();
  VTE_ASSIGN_OR_RETURN(m.bundle, LoadBundle(m.version_dir));
  absl::PrintF("model: %s, %s (LoadBundle %.0f ms)\n", m.name, m.origin,
               absl::ToDoubleMilliseconds(absl::Now() - t0));
  const std::string& id = m.bundle->manifest().env_id();
  m.env = absl::AsciiStrToLower(id.substr(0, id.find('-')));
  return m;
}

// --- the inputs --------------------------------------------------------------

struct Inputs {
  v1::Trajectory trajectory;
  std::vector<float> state, embedding;
  std::string origin;
};

absl::StatusOr<Inputs> MakeInputs(const Config& c, const Model& m) {
  const v1::ModelManifest& man = m.bundle->manifest();
  const int obs_dim = man.obs_dim(), act_dim = man.act_dim();
  Inputs in;
  in.trajectory.set_steps(c.steps);
  const std::string path =
      c.dataset.empty() ? absl::StrCat(VTE_SOURCE_ROOT, "/data/", m.env, ".h5")
                        : c.dataset;
  bool from_data = false;
  if (fs::exists(path)) {
    VTE_ASSIGN_OR_RETURN(TrajectoryDataset ds, ReadDataset(path));
    if (ds.attrs.obs_dim != obs_dim || ds.attrs.act_dim != act_dim) {
      return absl::InvalidArgumentError(
          absl::StrCat(path, ": dims do not match the model's"));
    }
    for (int i = 0; i < ds.num_episodes() && !from_data; ++i) {
      if (ds.episodes[i].length < c.steps) continue;
      auto obs = ds.EpisodeObservations(i).subspan(0, c.steps * obs_dim);
      auto act = ds.EpisodeActions(i).subspan(0, c.steps * act_dim);
      in.trajectory.mutable_observations()->Add(obs.begin(), obs.end());
      in.trajectory.mutable_actions()->Add(act.begin(), act.end());
      in.origin =
          absl::StrCat(path, " episode ", i, " (first ", c.steps, " steps)");
      from_data = true;
    }
  }
  if (!from_data) {
    Rng rng(static_cast<uint64_t>(c.seed));
    for (int i = 0; i < c.steps * obs_dim; ++i)
      in.trajectory.add_observations(rng.Uniform(-1.0, 1.0));
    for (int i = 0; i < c.steps * act_dim; ++i)
      in.trajectory.add_actions(rng.Uniform(-1.0, 1.0));
    in.origin = absl::StrCat("random uniform values, seed ", c.seed, " (no ",
                             path, " with a ", c.steps, "-step episode)");
  }
  in.state.assign(in.trajectory.observations().begin(),
                  in.trajectory.observations().begin() + obs_dim);
  // the embedding Act is conditioned on: the trajectory's own
  const TrajectoryInput view{
      absl::MakeConstSpan(in.trajectory.observations().data(),
                          in.trajectory.observations_size()),
      absl::MakeConstSpan(in.trajectory.actions().data(),
                          in.trajectory.actions_size()),
      c.steps,
      absl::MakeConstSpan(in.trajectory.rewards().data(),
                          in.trajectory.rewards_size())};
  std::vector<float> logvar;
  VTE_RETURN_IF_ERROR(
      m.bundle->Embed(absl::MakeConstSpan(&view, 1), &in.embedding, &logvar));
  return in;
}

// --- in-process forward cost
// ---------------------------------------------------

struct ForwardCost {
  double p50_us = 0, p99_us = 0, cpu_us = 0;  // wall per call; CPU mean
  int reps = 0;
};

// `pause` > 0 sleeps before every timed call, as a server worker idles
// between calls (its caches go cold meanwhile).
template <typename F>
absl::StatusOr<ForwardCost> TimeForward(int reps, absl::Duration pause, F&& f) {
  for (int i = 0; i < std::max(1, reps / 10); ++i) VTE_RETURN_IF_ERROR(f());
  std::vector<double> us(reps);
  double cpu = 0;
  for (int i = 0; i < reps; ++i) {
    if (pause > absl::ZeroDuration()) absl::SleepFor(pause);
    const double cpu0 = ThreadCpuSeconds();
    const absl::Time t = absl::Now();
    VTE_RETURN_IF_ERROR(f());
    us[i] = absl::ToDoubleMicroseconds(absl::Now() - t);
    cpu += ThreadCpuSeconds() - cpu0;
  }
  ForwardCost cost;
  cost.cpu_us = cpu / reps * 1e6;
  std::sort(us.begin(), us.end());
  cost.p50_us = us[reps / 2];
  cost.p99_us = us[std::min<int>(reps - 1, reps * 99 / 100)];
  cost.reps = reps;
  return cost;
}

// --- the servers -------------------------------------------------------------

struct Server {
  std::string name;
  bool echo = false;
  std::unique_ptr<ChildProcess> process;
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<v1::VteService::Stub> stub;
  int metrics_port = 0;  // 0: none (echo)
};

absl::StatusOr<Server> StartVteServer(const Config& c, const Model& m,
                                      const std::string& name,
                                      const std::string& tag,
                                      const std::string& binary,
                                      bool batching) {
  const std::string repo = c.work_dir + "/repo";
  fs::create_directories(repo);
  VTE_RETURN_IF_ERROR(WriteFileAtomically(
      repo + "/models.pbtxt",
      absl::StrCat("models { name: \"", m.name, "\" base_path: \"",
                   fs::path(m.version_dir).parent_path().string(), "\" }\n")));
  const std::string config = absl::StrFormat(
      "model_repository: \"%s\"\n"
      "poll_interval_seconds: 0\n"
      "worker_threads: %d\n"
      "torch_threads_per_worker: %d\n"
      "batching { enabled: %s max_batch_size: %d max_queue_delay_micros: %d }\n"
      "shutdown_grace_seconds: 2\n",
      repo, c.worker_threads, c.torch_threads, batching ? "true" : "false",
      c.max_batch_size, c.max_queue_delay_micros);
  const std::string config_path = c.work_dir + "/" + tag + ".pbtxt";
  VTE_RETURN_IF_ERROR(WriteFileAtomically(config_path, config));
  const std::string port_file = c.work_dir + "/" + tag + ".ports";
  Server s;
  s.name = name;
  VTE_ASSIGN_OR_RETURN(
      s.process,
      ChildProcess::Start(
          {binary, "--config", config_path, "--listen_address", "127.0.0.1:0",
           "--metrics_address", "127.0.0.1:0", "--admin_address", "127.0.0.1:0",
           "--port_file", port_file},
          LogTo(c.work_dir + "/" + tag + ".log"), port_file, absl::Minutes(3)));
  s.metrics_port = s.process->ports().count("metrics_port")
                       ? s.process->ports().at("metrics_port")
                       : 0;
  return s;
}

absl::StatusOr<Server> StartEchoServer(const Config& c, const Model& m,
                                       bool handoff) {
  const std::string tag = handoff ? "echo_handoff" : "echo";
  const std::string port_file = c.work_dir + "/" + tag + ".ports";
  std::vector<std::string> argv = {
      c.echo_binary,
      "--listen",
      "127.0.0.1:0",
      "--port_file",
      port_file,
      "--act_dim",
      absl::StrCat(m.bundle->manifest().act_dim()),
      "--embedding_dim",
      absl::StrCat(m.bundle->manifest().embedding_dim())};
  if (handoff) {
    argv.insert(argv.end(),
                {"--handoff", "--workers", absl::StrCat(c.worker_threads)});
  }
  Server s;
  s.name = handoff ? "echo hand-off" : "echo";
  s.echo = true;
  VTE_ASSIGN_OR_RETURN(
      s.process,
      ChildProcess::Start(argv, LogTo(c.work_dir + "/" + tag + ".log"),
                          port_file, absl::Minutes(1)));
  return s;
}

absl::StatusOr<std::vector<Server>> StartServers(const Config& c,
                                                 const Model& m) {
  std::vector<Server> servers;
  for (bool handoff : {false, true}) {
    VTE_ASSIGN_OR_RETURN(Server s, StartEchoServer(c, m, handoff));
    servers.push_back(std::move(s));
  }
  VTE_ASSIGN_OR_RETURN(Server off, StartVteServer(c, m, "vte-server", "vte",
                                                  c.server_binary, false));
  servers.push_back(std::move(off));
  VTE_ASSIGN_OR_RETURN(
      Server on, StartVteServer(c, m, "vte-server batching", "vte_batching",
                                c.server_binary, true));
  servers.push_back(std::move(on));
  if (!c.compare_binary.empty()) {
    VTE_ASSIGN_OR_RETURN(Server other,
                         StartVteServer(c, m, c.compare_label, "vte_compare",
                                        c.compare_binary, false));
    servers.push_back(std::move(other));
  }
  return servers;
}

absl::Status Connect(Server* s) {
  auto it = s->process->ports().find("grpc_port");
  if (it == s->process->ports().end())
    return absl::InternalError("no grpc_port in the port file");
  s->channel = client::MakeChannel(absl::StrCat("127.0.0.1:", it->second));
  if (!s->channel->WaitForConnected(
          absl::ToChronoTime(absl::Now() + absl::Seconds(30)))) {
    return absl::UnavailableError("cannot connect");
  }
  s->stub = v1::VteService::NewStub(s->channel);
  return absl::OkStatus();
}

// One call of each RPC to `s`, answers checked for shape and, against
// vte-server, for equality with the in-process forward pass.
absl::Status CheckAnswers(Server& s, const v1::ActRequest& act,
                          const v1::EmbedRequest& embed, const Model& m,
                          const Inputs& in) {
  const v1::ModelManifest& man = m.bundle->manifest();
  grpc::ClientContext c1, c2;
  c1.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(60)));
  c2.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(60)));
  v1::ActResponse a;
  v1::EmbedResponse e;
  if (grpc::Status st = s.stub->Act(&c1, act, &a); !st.ok())
    return absl::InternalError(absl::StrCat("Act: ", st.error_message()));
  if (grpc::Status st = s.stub->Embed(&c2, embed, &e); !st.ok())
    return absl::InternalError(absl::StrCat("Embed: ", st.error_message()));
  if (a.actions_size() != man.act_dim() || e.embeddings_size() != 1 ||
      e.embeddings(0).mean_size() != man.embedding_dim()) {
    return absl::InternalError("an answer has the wrong shape");
  }
  if (s.echo) return absl::OkStatus();
  std::vector<float> actions;
  VTE_RETURN_IF_ERROR(m.bundle->Act(in.state, in.embedding, true, 0, &actions));
  for (int i = 0; i < man.act_dim(); ++i) {
    if (std::abs(actions[i] - a.actions(i)) > 1e-4f)
      return absl::InternalError("Act answered other actions than in-process");
  }
  for (int i = 0; i < man.embedding_dim(); ++i) {
    if (std::abs(in.embedding[i] - e.embeddings(0).mean(i)) >
        1e-4f * std::max(1.0f, std::abs(in.embedding[i]))) {
      return absl::InternalError("Embed answered another mean than in-process");
    }
  }
  return absl::OkStatus();
}

// --- measured windows
// ---------------------------------------------------------

// CPU times and the server's metrics at one moment.
struct Snapshot {
  double server_cpu_s = 0, client_cpu_s = 0;
  MetricSamples metrics;
};

Snapshot Take(const Server& s) {
  Snapshot snap;
  snap.server_cpu_s = s.process->CpuSeconds().value_or(0);
  snap.client_cpu_s = ProcessCpuSeconds();
  if (s.metrics_port) {
    snap.metrics = ScrapeMetrics(s.metrics_port).value_or(MetricSamples());
  }
  return snap;
}

// What vte-server's histograms say about the measured windows (means).
struct Stages {
  double request_us = 0;    // arrival to reply, server-side
  double queue_us = 0;      // queued to picked up by a worker
  double inference_us = 0;  // one forward pass
  double calls_per_pass = 0;
  bool valid = false;
};

struct Cell {
  client::LoadReport load;
  double server_cpu_s = 0, client_cpu_s = 0;
  double load_average = 0;
  MetricSamples metrics;  // the server's, differenced over the windows
  Stages stages;
  double per_call_us(double seconds) const {
    return load.completions ? seconds / load.completions * 1e6 : 0;
  }
  double server_cpu_us() const { return per_call_us(server_cpu_s); }
  double client_cpu_us() const { return per_call_us(client_cpu_s); }
};

void Merge(const client::LoadReport& r, client::LoadReport* into) {
  into->calls += r.calls;
  into->completions += r.completions;
  into->errors += r.errors;
  for (const auto& [code, n] : r.errors_by_code)
    into->errors_by_code[code] += n;
  if (into->first_error.empty()) into->first_error = r.first_error;
  into->seconds += r.seconds;
  into->latencies_us.insert(into->latencies_us.end(), r.latencies_us.begin(),
                            r.latencies_us.end());
}

void AddDifference(const Snapshot& before, const Snapshot& after, Cell* cell) {
  cell->server_cpu_s += after.server_cpu_s - before.server_cpu_s;
  cell->client_cpu_s += after.client_cpu_s - before.client_cpu_s;
  for (const auto& [series, value] : after.metrics) {
    auto it = before.metrics.find(series);
    cell->metrics[series] +=
        value - (it == before.metrics.end() ? 0.0 : it->second);
  }
}

Stages StagesFrom(const MetricSamples& d, const std::string& method) {
  const std::vector<std::string> m = {absl::StrCat("method=\"", method, "\"")};
  Stages s;
  const double requests = SumOf(d, "vte_request_duration_seconds_count", m);
  const double passes = SumOf(d, "vte_inference_duration_seconds_count", m);
  const double waits = SumOf(d, "vte_queue_wait_seconds_count");
  if (requests <= 0 || passes <= 0 || waits <= 0) return s;
  s.request_us =
      SumOf(d, "vte_request_duration_seconds_sum", m) / requests * 1e6;
  s.inference_us =
      SumOf(d, "vte_inference_duration_seconds_sum", m) / passes * 1e6;
  s.queue_us = SumOf(d, "vte_queue_wait_seconds_sum") / waits * 1e6;
  s.calls_per_pass = SumOf(d, "vte_batch_calls_sum", m) / passes;
  s.valid = true;
  return s;
}

// One window of closed-loop load on `s`; CPU times and metrics are taken by
// a second thread at the edges of the measured part.
client::LoadReport RunWindow(Server& s, const client::LoadOptions& o,
                             const client::AsyncCall& issue, Cell* cell) {
  const absl::Time start = absl::Now();
  Snapshot before, after;
  std::thread sampler([&] {
    absl::SleepFor(start + o.warmup - absl::Now());
    before = Take(s);
    absl::SleepFor(start + o.warmup + o.duration - absl::Now());
    after = Take(s);
  });
  client::LoadReport r = client::RunClosedLoop(o, issue);
  sampler.join();
  AddDifference(before, after, cell);
  cell->load_average = std::max(cell->load_average, LoadAverage1());
  Merge(r, &cell->load);
  return r;
}

// --- the report --------------------------------------------------------------

std::string Ms(double us) { return absl::StrFormat("%.3f", us / 1e3); }
std::string RpcTitle(const std::string& rpc) {
  return rpc == "act" ? "Act" : "Embed";
}

}  // namespace

int Main(int argc, char** argv) {
  Config c;
  FlagSet flags;
  flags.Double("duration", &c.duration,
               "Act: measured seconds per concurrency and server");
  flags.Double("embed_duration", &c.embed_duration,
               "Embed: measured seconds per concurrency and server");
  flags.Double("warmup", &c.warmup, "Act: unmeasured seconds before a window");
  flags.Double("embed_warmup", &c.embed_warmup,
               "Embed: unmeasured seconds before a window");
  flags.Int("rounds", &c.rounds,
            "windows per cell, the servers alternating (duration split)");
  flags.String("concurrency", &c.concurrency, "calls in flight, a list");
  flags.String("rpcs", &c.rpcs, "act, embed or both");
  flags.String("models", &c.models,
               "model repository (models.pbtxt); none usable: untrained");
  flags.String("model", &c.model, "model name (default: the first shipped)");
  flags.String("dataset", &c.dataset,
               "trajectory source (default <source>/data/<env>.h5)");
  flags.String("untrained_config", &c.untrained_config,
               "untrained bundle of this pipeline config's sizes, not tiny");
  flags.Int("steps", &c.steps, "steps of the Embed trajectory");
  flags.Int("seed", &c.seed, "seed of random inputs and untrained weights");
  flags.Int("forward_reps", &c.forward_reps,
            "in-process Act calls timed (Embed: a tenth)");
  flags.Int("worker_threads", &c.worker_threads, "vte-server workers");
  flags.Int("torch_threads", &c.torch_threads,
            "libtorch + OpenBLAS threads in every process");
  flags.Int("max_batch_size", &c.max_batch_size, "batching server's setting");
  flags.Int("max_queue_delay_micros", &c.max_queue_delay_micros,
            "batching server's setting");
  flags.String("work_dir", &c.work_dir,
               "configs, logs, untrained bundle (default: a fresh /tmp dir)");
  flags.String("server_binary", &c.server_binary, "vte-server");
  flags.String("echo_binary", &c.echo_binary, "echo_server");
  flags.String("trainer_binary", &c.trainer_binary,
               "vte-trainer (its untrained-bundle command)");
  flags.String("compare_binary", &c.compare_binary,
               "another vte-server build to measure beside (batching off)");
  flags.String("compare_label", &c.compare_label, "its name in the tables");
  std::vector<std::string> args(argv + 1, argv + argc);
  if (int rc = ParseCommandFlags("serving_bench", "[flags]", args, flags);
      rc >= 0) {
    return rc;
  }
  auto concurrencies = ParseInts(c.concurrency);
  std::vector<std::string> rpcs =
      absl::StrSplit(c.rpcs, ',', absl::SkipEmpty());
  bool rpcs_ok = !rpcs.empty();
  for (const std::string& r : rpcs) rpcs_ok &= r == "act" || r == "embed";
  if (!concurrencies.ok() || !rpcs_ok || !(c.duration > 0) ||
      !(c.embed_duration > 0) || c.warmup < 0 || c.embed_warmup < 0 ||
      c.rounds < 1 || c.steps < 1 || c.forward_reps < 10 ||
      c.torch_threads < 1 || c.worker_threads < 1) {
    std::fprintf(stderr,
                 "serving_bench: need --concurrency counts, --rpcs act,embed, "
                 "positive durations/--rounds/--steps/--torch_threads/"
                 "--worker_threads, --forward_reps >= 10\n");
    return 2;
  }
  if (c.work_dir.empty())
    c.work_dir = absl::StrCat(fs::temp_directory_path().string(),
                              "/serving_bench_", getpid());
  fs::create_directories(c.work_dir);

  SetComputeThreads(c.torch_threads);
  const double load_start = LoadAverage1();
  absl::PrintF(
      "machine: %d CPUs, load average %.2f at start; this process: %s; each "
      "vte-server: %d workers, %d torch thread(s)\n",
      static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN)), load_start,
      DescribeComputeThreads(), c.worker_threads, c.torch_threads);

  auto model = FindModel(c);
  if (!model.ok()) {
    std::fprintf(stderr, "serving_bench: %s\n",
                 std::string(model.status().message()).c_str());
    return 1;
  }
  const v1::ModelManifest& man = model->bundle->manifest();
  auto inputs = MakeInputs(c, *model);
  if (!inputs.ok()) {
    std::fprintf(stderr, "serving_bench: %s\n",
                 std::string(inputs.status().message()).c_str());
    return 1;
  }
  absl::PrintF("dims: obs %d, act %d, embedding %d; trajectory: %s\n",
               man.obs_dim(), man.act_dim(), man.embedding_dim(),
               inputs->origin);

  // in-process forward cost, before any server competes for the cores
  std::vector<float> actions, mu, logvar;
  const TrajectoryInput view{
      absl::MakeConstSpan(inputs->trajectory.observations().data(),
                          inputs->trajectory.observations_size()),
      absl::MakeConstSpan(inputs->trajectory.actions().data(),
                          inputs->trajectory.actions_size()),
      c.steps,
      absl::MakeConstSpan(inputs->trajectory.rewards().data(),
                          inputs->trajectory.rewards_size())};
  auto act_once = [&] {
    return model->bundle->Act(inputs->state, inputs->embedding, true, 0,
                              &actions);
  };
  auto act_cost = TimeForward(c.forward_reps, absl::ZeroDuration(), act_once);
  auto act_paused_cost =
      TimeForward(c.forward_reps, absl::Microseconds(300), act_once);
  auto embed_cost =
      TimeForward(std::max(10, c.forward_reps / 10), absl::ZeroDuration(), [&] {
        return model->bundle->Embed(absl::MakeConstSpan(&view, 1), &mu,
                                    &logvar);
      });
  if (!act_cost.ok() || !act_paused_cost.ok() || !embed_cost.ok()) {
    std::fprintf(stderr, "serving_bench: in-process forward failed\n");
    return 1;
  }

  auto started = StartServers(c, *model);
  if (!started.ok()) {
    std::fprintf(stderr, "serving_bench: %s\n",
                 std::string(started.status().message()).c_str());
    return 1;
  }
  std::vector<Server> servers = *std::move(started);
  v1::ActRequest act;
  act.mutable_model_spec()->set_name(model->name);
  act.set_num_states(1);
  act.mutable_states()->Add(inputs->state.begin(), inputs->state.end());
  act.mutable_embeddings()->Add(inputs->embedding.begin(),
                                inputs->embedding.end());
  v1::EmbedRequest embed;
  embed.mutable_model_spec()->set_name(model->name);
  *embed.add_trajectories() = inputs->trajectory;
  for (Server& s : servers) {
    absl::Status st = Connect(&s);
    if (st.ok()) st = CheckAnswers(s, act, embed, *model, *inputs);
    if (!st.ok()) {
      std::fprintf(stderr, "serving_bench: %s: %s\n", s.name.c_str(),
                   std::string(st.message()).c_str());
      return 1;
    }
  }
  absl::PrintF("request sizes: Act %d bytes, Embed %d bytes\n",
               act.ByteSizeLong(), embed.ByteSizeLong());

  // the measured cells, servers alternating within each (rpc, concurrency)
  std::map<std::tuple<std::string, int, size_t>, Cell> cells;
  const int max_c =
      *std::max_element(concurrencies->begin(), concurrencies->end());
  std::vector<v1::ActResponse> act_out(max_c);
  std::vector<v1::EmbedResponse> embed_out(max_c);
  bool errors = false;
  for (const std::string& rpc : rpcs) {
    const bool is_act = rpc == "act";
    for (int conc : *concurrencies) {
      for (int round = 0; round < c.rounds; ++round) {
        for (size_t k = 0; k < servers.size(); ++k) {
          Server& s = servers[k];
          auto* async = s.stub->async();
          client::LoadOptions o;
          o.concurrency = conc;
          o.timeout = absl::Seconds(120);
          o.warmup = absl::Seconds(is_act ? c.warmup : c.embed_warmup);
          o.duration = absl::Seconds((is_act ? c.duration : c.embed_duration) /
                                     c.rounds);
          client::LoadReport r = RunWindow(
              s, o,
              [&](int slot, grpc::ClientContext* context,
                  std::function<void(grpc::Status)> done) {
                if (is_act) {
                  act_out[slot].Clear();
                  async->Act(context, &act, &act_out[slot], std::move(done));
                } else {
                  embed_out[slot].Clear();
                  async->Embed(context, &embed, &embed_out[slot],
                               std::move(done));
                }
              },
              &cells[{rpc, conc, k}]);
          if (r.errors > 0) {
            errors = true;
            absl::FPrintF(stderr, "%s c=%d %s: %s\n", rpc, conc, s.name,
                          client::FormatReport(r));
          }
        }
      }
      for (size_t k = 0; k < servers.size(); ++k) {
        Cell& cell = cells[{rpc, conc, k}];
        std::sort(cell.load.latencies_us.begin(), cell.load.latencies_us.end());
        if (!servers[k].echo)
          cell.stages = StagesFrom(cell.metrics, RpcTitle(rpc));
      }
    }
  }
  for (const Server& s : servers) {
    if (!s.process->alive()) {
      absl::FPrintF(stderr, "serving_bench: %s died:\n%s\n", s.name,
                    s.process->LogTail());
      errors = true;
    }
  }

  // the report
  double load_max = 0;
  for (const auto& [key, cell] : cells)
    load_max = std::max(load_max, cell.load_average);
  absl::PrintF(
      "\nload average %.2f at start, %.2f at the end, at most %.2f after a "
      "window; per cell %.1f s (Act) / %.1f s (Embed) measured in %d "
      "alternating windows, each after %.1f / %.1f s of warm-up\n\n",
      load_start, LoadAverage1(), load_max, c.duration, c.embed_duration,
      c.rounds, c.warmup, c.embed_warmup);
  absl::PrintF(
      "| rpc | concurrency | server | p50 ms | p90 ms | p99 ms | p99.9 ms | "
      "calls/s | p50 - echo ms | calls/s / echo | server CPU us/call | "
      "client CPU us/call |\n"
      "|---|--:|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|\n");
  for (const std::string& rpc : rpcs) {
    for (int conc : *concurrencies) {
      const Cell& echo = cells[{rpc, conc, 0}];
      for (size_t k = 0; k < servers.size(); ++k) {
        const Cell& cell = cells[{rpc, conc, k}];
        const client::LoadReport& r = cell.load;
        const bool floor = k == 0;
        absl::PrintF(
            "| %s | %d | %s | %s | %s | %s | %s | %.0f | %s | %s | %.0f | "
            "%.0f |\n",
            RpcTitle(rpc), conc, servers[k].name, Ms(r.Percentile(50)),
            Ms(r.Percentile(90)), Ms(r.Percentile(99)), Ms(r.Percentile(99.9)),
            r.calls_per_second(),
            floor ? "" : Ms(r.Percentile(50) - echo.load.Percentile(50)),
            floor ? ""
                  : absl::StrFormat("%.2f", r.calls_per_second() /
                                                echo.load.calls_per_second()),
            cell.server_cpu_us(), cell.client_cpu_us());
      }
    }
  }

  absl::PrintF(
      "\nIn-process forward (Bundle::Act / Bundle::Embed on this thread, no "
      "gRPC):\n\n"
      "| call | p50 ms | p99 ms | CPU ms/call | reps |\n|---|--:|--:|--:|--:|\n"
      "| Act, 1 state | %s | %s | %s | %d |\n"
      "| Act, 1 state, each after 0.3 ms asleep | %s | %s | %s | %d |\n"
      "| Embed, 1 x %d steps | %s | %s | %s | %d |\n",
      Ms(act_cost->p50_us), Ms(act_cost->p99_us), Ms(act_cost->cpu_us),
      act_cost->reps, Ms(act_paused_cost->p50_us), Ms(act_paused_cost->p99_us),
      Ms(act_paused_cost->cpu_us), act_paused_cost->reps, c.steps,
      Ms(embed_cost->p50_us), Ms(embed_cost->p99_us), Ms(embed_cost->cpu_us),
      embed_cost->reps);

  absl::PrintF(
      "\nvte-server stages (means of its own histograms over the measured "
      "windows; \"other\" = request - queue wait - forward pass: model "
      "lookup, validation, response fill; unbatched rows only):\n\n"
      "| rpc | concurrency | server | request ms | queue wait ms | forward ms "
      "| calls/forward | other ms |\n|---|--:|---|--:|--:|--:|--:|--:|\n");
  for (const std::string& rpc : rpcs) {
    for (int conc : *concurrencies) {
      for (size_t k = 0; k < servers.size(); ++k) {
        const Stages& s = cells[{rpc, conc, k}].stages;
        if (!s.valid) continue;
        // with batches of varying size the per-pass mean is not what a call
        // waits for, so "other" is left out
        const bool unbatched = s.calls_per_pass < 1.001;
        absl::PrintF(
            "| %s | %d | %s | %s | %s | %s | %.2f | %s |\n", RpcTitle(rpc),
            conc, servers[k].name, Ms(s.request_us), Ms(s.queue_us),
            Ms(s.inference_us), s.calls_per_pass,
            unbatched ? Ms(s.request_us - s.queue_us - s.inference_us) : "");
      }
    }
  }

  // the serving goal: Act at concurrency 1 within 0.1 ms (p50) and 80 %
  // (calls/s) of the echo; the throughput also where batching can help
  if (std::find(rpcs.begin(), rpcs.end(), "act") != rpcs.end() &&
      std::find(concurrencies->begin(), concurrencies->end(), 1) !=
          concurrencies->end()) {
    const Cell& echo = cells[{"act", 1, 0}];
    const Cell& vte = cells[{"act", 1, 2}];
    const double dp50 = vte.load.Percentile(50) - echo.load.Percentile(50);
    const double ratio =
        vte.load.calls_per_second() / echo.load.calls_per_second();
    const double cpu_ratio = (echo.server_cpu_us() + echo.client_cpu_us()) /
                             (vte.server_cpu_us() + vte.client_cpu_us());
    absl::PrintF(
        "\nGoal: Act at concurrency 1, vte-server (batching off) "
        "vs echo:\n"
        "- p50 %s ms vs %s ms: +%s ms (goal <= 0.100): %s\n"
        "- calls/s %.0f vs %.0f: %.0f %% (goal >= 80 %%): %s\n"
        "- CPU per call, client + server: %.0f vs %.0f us: the echo's is "
        "%.0f %% of ours (the calls/s ratio a CPU-bound machine would see)\n",
        Ms(vte.load.Percentile(50)), Ms(echo.load.Percentile(50)), Ms(dp50),
        dp50 <= 100 ? "met" : "MISSED", vte.load.calls_per_second(),
        echo.load.calls_per_second(), 100 * ratio,
        ratio >= 0.8 ? "met" : "MISSED",
        vte.server_cpu_us() + vte.client_cpu_us(),
        echo.server_cpu_us() + echo.client_cpu_us(), 100 * cpu_ratio);
    const int top = max_c;
    const Cell& echo_top = cells[{"act", top, 0}];
    const Cell& batching_top = cells[{"act", top, 3}];
    const double top_ratio =
        batching_top.load.calls_per_second() / echo_top.load.calls_per_second();
    absl::PrintF(
        "- at concurrency %d with batching on: calls/s %.0f vs %.0f: %.0f %% "
        "(goal >= 80 %%): %s\n",
        top, batching_top.load.calls_per_second(),
        echo_top.load.calls_per_second(), 100 * top_ratio,
        top_ratio >= 0.8 ? "met" : "MISSED");
  }
  servers.clear();  // SIGTERM each server
  return errors ? 1 : 0;
}

}  // namespace vte::bench

int main(int argc, char** argv) { return vte::bench::Main(argc, argv); }
