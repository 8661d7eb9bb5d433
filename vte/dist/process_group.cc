#include "vte/dist/process_group.h"

#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "google/protobuf/text_format.h"
#include "vte/dist/exception_message.h"
#include "vte/util/file_util.h"
#include "vte/util/status_macros.h"

namespace vte {
namespace {

using dist_internal::CurrentExceptionMessage;

std::vector<uint8_t> Bytes(const std::string& s) {
  return std::vector<uint8_t>(s.begin(), s.end());
}
std::string Text(const std::vector<uint8_t>& b) {
  return std::string(b.begin(), b.end());
}
std::string HeartbeatKey(int rank) { return absl::StrCat("heartbeat/", rank); }

c10::intrusive_ptr<c10d::TCPStore> ConnectStore(const DistributedOptions& o,
                                                bool server) {
  c10d::TCPStoreOptions so;
  so.port = static_cast<uint16_t>(o.master_port);
  so.isServer = server;
  so.numWorkers = static_cast<size_t>(o.world_size);
  so.waitWorkers = false;
  so.timeout = o.timeout;
  return c10::make_intrusive<c10d::TCPStore>(o.master_addr, so);
}

}  // namespace

struct ProcessGroup::Impl {
  c10::intrusive_ptr<c10d::TCPStore> store;      // the training thread's
  c10::intrusive_ptr<c10d::TCPStore> heartbeat;  // the heartbeat thread's
  c10::intrusive_ptr<c10d::ProcessGroup> gloo;
  std::chrono::milliseconds interval{500};
  std::thread beater;
  std::mutex mu;
  std::condition_variable cv;
  bool stop = false;

  void Beat(int rank) {
    std::unique_lock<std::mutex> lock(mu);
    while (!stop) {
      try {
        heartbeat->add(HeartbeatKey(rank), 1);
      } catch (...) {
        return;  // the store is gone: the collectives will say so
      }
      cv.wait_for(lock, interval, [&] { return stop; });
    }
  }
  ~Impl() {
    {
      std::lock_guard<std::mutex> lock(mu);
      stop = true;
    }
    cv.notify_all();
    if (beater.joinable()) beater.join();
  }
};

ProcessGroup::ProcessGroup(Passkey, DistributedOptions options,
                           std::unique_ptr<Impl> impl)
    : options_(std::move(options)), impl_(std::move(impl)) {}

ProcessGroup::~ProcessGroup() = default;

absl::StatusOr<std::unique_ptr<ProcessGroup>> ProcessGroup::Join(
    const DistributedOptions& o, uint64_t run_digest,
    std::chrono::milliseconds heartbeat) {
  auto impl = std::make_unique<Impl>();
  impl->interval = heartbeat;
  if (!o.distributed()) {
    return std::make_unique<ProcessGroup>(Passkey{}, o, std::move(impl));
  }
  const std::string where = absl::StrCat(o.master_addr, ":", o.master_port);
  try {
    impl->store = ConnectStore(o, /*server=*/o.rank == 0);
    impl->heartbeat = ConnectStore(o, /*server=*/false);
  } catch (...) {
    return absl::UnavailableError(absl::StrCat(
        "rank ", o.rank, ": the rendezvous store at ", where, " cannot be ",
        o.rank == 0 ? "hosted" : "reached", ": ", CurrentExceptionMessage()));
  }
  // ALGO: every rank compares what it trains with rank 0 before any
  // collective; rank 0 publishes one verdict all ranks obey
  const std::string mine = absl::StrFormat("%016x", run_digest);
  try {
    impl->store->set(absl::StrCat("digest/", o.rank), Bytes(mine));
    if (o.rank == 0) {
      std::vector<std::string> odd;
      for (int r = 1; r < o.world_size; ++r) {
        const std::string key = absl::StrCat("digest/", r);
        impl->store->wait({key}, o.timeout);
        const std::string theirs = Text(impl->store->get(key));
        if (theirs != mine) {
          odd.push_back(absl::StrCat("rank ", r, " has digest ", theirs));
        }
      }
      impl->store->set(
          "verdict",
          Bytes(odd.empty()
                    ? std::string("ok")
                    : absl::StrCat(absl::StrJoin(odd, ", "), ", rank 0 has ",
                                   mine,
                                   ": the ranks were started with another "
                                   "config or dataset")));
    }
    impl->store->wait({"verdict"}, o.timeout);
    const std::string verdict = Text(impl->store->get("verdict"));
    if (verdict != "ok") {
      // rank 0 hosts the store: it stays until every rank has read why
      const int64_t read = impl->store->add("verdict_read", 1);
      if (o.rank == 0) {
        const auto until = std::chrono::steady_clock::now() + o.timeout;
        for (int64_t n = read;
             n < o.world_size && std::chrono::steady_clock::now() < until;
             n = impl->store->add("verdict_read", 0)) {
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
      }
      return absl::FailedPreconditionError(
          absl::StrCat("rank ", o.rank, " refused at rendezvous: ", verdict));
    }
  } catch (...) {
    return absl::DeadlineExceededError(absl::StrCat(
        "rank ", o.rank, ": not every one of ", o.world_size,
        " ranks joined at ", where, " within ",
        absl::FormatDuration(absl::Milliseconds(o.timeout.count())), ": ",
        CurrentExceptionMessage()));
  }
  try {
    auto gloo_options = c10d::ProcessGroupGloo::Options::create(o.timeout);
    const bool loopback =
        o.master_addr == "127.0.0.1" || o.master_addr == "localhost";
    const char* iface = std::getenv("GLOO_SOCKET_IFNAME");
    gloo_options->devices.push_back(
        iface != nullptr && *iface != '\0'
            ? c10d::ProcessGroupGloo::createDeviceForInterface(iface)
        : loopback
            ? c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1")
            : c10d::ProcessGroupGloo::createDefaultDevice());
    gloo_options->threads = 1;
    impl->gloo = c10::make_intrusive<c10d::ProcessGroupGloo>(
        impl->store, o.rank, o.world_size, gloo_options);
  } catch (...) {
    return absl::UnavailableError(absl::StrCat(
        "rank ", o.rank,
        ": the Gloo group did not form: ", CurrentExceptionMessage()));
  }
  Impl* raw = impl.get();
  const int rank = o.rank;
  impl->beater = std::thread([raw, rank] { raw->Beat(rank); });
  return std::make_unique<ProcessGroup>(Passkey{}, o, std::move(impl));
}

c10d::ProcessGroup* ProcessGroup::gloo() const { return impl_->gloo.get(); }

absl::Status ProcessGroup::CollectiveError(const std::string& what,
                                           const std::string& cause) {
  const std::string head =
      absl::StrCat("rank ", options_.rank, ": ", what, " failed");
  // two looks at the heartbeat counters, two intervals apart
  std::vector<int64_t> first(options_.world_size), second;
  try {
    for (int r = 0; r < options_.world_size; ++r)
      first[r] = impl_->store->add(HeartbeatKey(r), 0);
    std::this_thread::sleep_for(2 * impl_->interval + impl_->interval / 2);
    std::vector<std::string> dead;
    for (int r = 0; r < options_.world_size; ++r) {
      if (r != options_.rank &&
          impl_->store->add(HeartbeatKey(r), 0) == first[r]) {
        dead.push_back(absl::StrCat(r));
      }
    }
    if (!dead.empty()) {
      return absl::UnavailableError(
          absl::StrCat(head, ": rank", dead.size() > 1 ? "s " : " ",
                       absl::StrJoin(dead, ", "), " stopped (", cause, ")"));
    }
  } catch (...) {
    return absl::UnavailableError(
        absl::StrCat(head, ": rank 0 stopped (its rendezvous store at ",
                     options_.master_addr, ":", options_.master_port,
                     " is gone; ", cause, ")"));
  }
  return absl::UnavailableError(absl::StrCat(head, ": ", cause));
}

absl::Status ProcessGroup::AllReduceSum(std::vector<at::Tensor>& tensors) {
  if (!options_.distributed() || tensors.empty()) return absl::OkStatus();
  try {
    c10d::AllreduceOptions ao;
    ao.timeout = options_.timeout;
    WaitForWork(*impl_->gloo->allreduce(tensors, ao), options_.timeout);
  } catch (...) {
    return CollectiveError("all-reduce", CurrentExceptionMessage());
  }
  return absl::OkStatus();
}

absl::Status ProcessGroup::Broadcast(std::vector<at::Tensor>& tensors,
                                     int root) {
  if (!options_.distributed() || tensors.empty()) return absl::OkStatus();
  try {
    for (at::Tensor& t : tensors) {
      std::vector<at::Tensor> one = {t};
      c10d::BroadcastOptions bo;
      bo.rootRank = root;
      bo.timeout = options_.timeout;
      WaitForWork(*impl_->gloo->broadcast(one, bo), options_.timeout);
    }
  } catch (...) {
    return CollectiveError("broadcast", CurrentExceptionMessage());
  }
  return absl::OkStatus();
}

absl::Status ProcessGroup::Barrier() {
  if (!options_.distributed()) return absl::OkStatus();
  try {
    c10d::BarrierOptions bo;
    bo.timeout = options_.timeout;
    WaitForWork(*impl_->gloo->barrier(bo), options_.timeout);
  } catch (...) {
    return CollectiveError("barrier", CurrentExceptionMessage());
  }
  return absl::OkStatus();
}

absl::StatusOr<std::unique_ptr<ProcessGroup>> JoinRun(
    const DistributedOptions& options, const google::protobuf::Message* config,
    const std::vector<std::string>& files,
    const std::vector<std::string>& extras) {
  if (!options.distributed()) return nullptr;
  std::string what;
  if (config != nullptr)
    google::protobuf::TextFormat::PrintToString(*config, &what);
  for (const std::string& path : files) {
    VTE_ASSIGN_OR_RETURN(const uint64_t digest, FileFnv1a64(path));
    absl::StrAppend(&what, "\n", digest);
  }
  for (const std::string& extra : extras) absl::StrAppend(&what, "\n", extra);
  return ProcessGroup::Join(options, Fnv1a64(what));
}

void WaitForWork(c10d::Work& work, std::chrono::milliseconds timeout) {
  constexpr auto kPoll = std::chrono::milliseconds(20);
  const auto until =
      std::chrono::steady_clock::now() + std::min(kPoll, timeout);
  while (!work.isCompleted() && std::chrono::steady_clock::now() < until)
    std::this_thread::yield();
  work.wait(timeout);  // the result, or its error
}

}  // namespace vte
