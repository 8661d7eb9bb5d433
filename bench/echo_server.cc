// echo_server: the floor a gRPC model server cannot beat on this machine.
// It implements vte.v1.VteService's Act and Embed over the same callback API
// and with the same message size limits as vte-server, and answers every
// call at once, on the gRPC reaction thread, with a correctly shaped
// response of zeros (act_dim values per state, embedding_dim per
// trajectory): no model lookup, no validation, no worker hand-off, no
// inference. serving_bench runs it beside vte-server.
//
// With --handoff the answer is filled and finished on a worker thread
// instead (a mutex + condition-variable queue, as vte-server's inference
// pool hands calls over), which isolates what that hand-off costs.
//
//   echo_server --listen 127.0.0.1:0 --port_file ports.txt --act_dim 6
//               --embedding_dim 10 [--handoff --workers 2]
#include <grpcpp/grpcpp.h>
#include <signal.h>

#include <algorithm>
#include <condition_variable>
#include <csignal>
#include <deque>
#include <functional>
#include <iostream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "vte/util/cli.h"
#include "vte/util/file_util.h"
#include "vte/v1/vte_service.grpc.pb.h"

namespace vte {
namespace {

volatile std::sig_atomic_t g_stop = 0;
extern "C" void OnStop(int) { g_stop = 1; }

// Runs closures on `threads` worker threads, first come first served.
class Workers {
 public:
  explicit Workers(int threads) {
    for (int i = 0; i < threads; ++i) threads_.emplace_back([this] { Loop(); });
  }
  ~Workers() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stopping_ = true;
    }
    cv_.notify_all();
    for (std::thread& t : threads_) t.join();
  }
  void Post(std::function<void()> f) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      queue_.push_back(std::move(f));
    }
    cv_.notify_one();
  }

 private:
  void Loop() {
    while (true) {
      std::function<void()> f;
      {
        std::unique_lock<std::mutex> lock(mu_);
        cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
        if (queue_.empty()) return;
        f = std::move(queue_.front());
        queue_.pop_front();
      }
      f();
    }
  }
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> queue_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

class EchoService final : public v1::VteService::CallbackService {
 public:
  // `workers` null: answer on the reaction thread.
  EchoService(int act_dim, int embedding_dim, Workers* workers)
      : act_dim_(act_dim), embedding_dim_(embedding_dim), workers_(workers) {}

  grpc::ServerUnaryReactor* Act(grpc::CallbackServerContext* context,
                                const v1::ActRequest* request,
                                v1::ActResponse* response) override {
    grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
    Answer([=] {
      *response->mutable_model_spec() = request->model_spec();
      response->set_act_dim(act_dim_);
      response->mutable_actions()->Resize(
          std::max(0, request->num_states()) * act_dim_, 0.0f);
      reactor->Finish(grpc::Status::OK);
    });
    return reactor;
  }

  grpc::ServerUnaryReactor* Embed(grpc::CallbackServerContext* context,
                                  const v1::EmbedRequest* request,
                                  v1::EmbedResponse* response) override {
    grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
    Answer([=] {
      *response->mutable_model_spec() = request->model_spec();
      response->set_embedding_dim(embedding_dim_);
      response->mutable_embeddings()->Reserve(request->trajectories_size());
      for (int i = 0; i < request->trajectories_size(); ++i) {
        v1::Embedding* e = response->add_embeddings();
        e->mutable_mean()->Resize(embedding_dim_, 0.0f);
        e->mutable_log_variance()->Resize(embedding_dim_, 0.0f);
      }
      reactor->Finish(grpc::Status::OK);
    });
    return reactor;
  }

 private:
  void Answer(std::function<void()> fill_and_finish) {
    if (workers_ == nullptr) {
      fill_and_finish();
    } else {
      workers_->Post(std::move(fill_and_finish));
    }
  }

  const int act_dim_;
  const int embedding_dim_;
  Workers* const workers_;
};

int Main(int argc, char** argv) {
  std::string listen = "127.0.0.1:0", port_file;
  int act_dim = 0, embedding_dim = 0, workers = 2;
  bool handoff = false;
  // vte-server's default (ServerLimits.max_message_bytes)
  int64_t max_message_bytes = int64_t{64} << 20;
  FlagSet flags;
  flags.String("listen", &listen,
               "gRPC listen address host:port (port 0: any)");
  flags.String("port_file", &port_file,
               "once serving, write \"grpc_port=N\\n\" here");
  flags.Int("act_dim", &act_dim, "actions per state in Act answers");
  flags.Int("embedding_dim", &embedding_dim,
            "values per embedding in Embed answers");
  flags.Int("max_message_bytes", &max_message_bytes,
            "largest request and response, as vte-server's limit");
  flags.Bool("handoff", &handoff,
             "answer from a worker thread, not the reaction thread");
  flags.Int("workers", &workers, "worker threads with --handoff");
  std::vector<std::string> args(argv + 1, argv + argc);
  if (int rc = ParseCommandFlags(
          "echo_server", "--act_dim N --embedding_dim M [flags]", args, flags);
      rc >= 0) {
    return rc;
  }
  if (act_dim < 1 || embedding_dim < 1 || workers < 1 ||
      max_message_bytes < 1 || max_message_bytes > (int64_t{1} << 31) - 1) {
    std::cerr
        << "echo_server: --act_dim, --embedding_dim, --workers must be >= 1, "
           "--max_message_bytes in [1, 2^31)\n";
    return 2;
  }

  struct sigaction stop = {};
  stop.sa_handler = OnStop;
  sigemptyset(&stop.sa_mask);
  sigaction(SIGTERM, &stop, nullptr);
  sigaction(SIGINT, &stop, nullptr);

  std::unique_ptr<Workers> pool;
  if (handoff) pool = std::make_unique<Workers>(workers);
  EchoService service(act_dim, embedding_dim, pool.get());
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(listen, grpc::InsecureServerCredentials(), &port);
  builder.RegisterService(&service);
  builder.SetMaxReceiveMessageSize(static_cast<int>(max_message_bytes));
  builder.SetMaxSendMessageSize(static_cast<int>(max_message_bytes));
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (server == nullptr || port == 0) {
    std::cerr << "echo_server: cannot listen on " << listen << "\n";
    return 1;
  }
  if (!port_file.empty()) {
    if (auto s = WriteFileAtomically(port_file,
                                     absl::StrCat("grpc_port=", port, "\n"));
        !s.ok()) {
      std::cerr << "echo_server: " << s.message() << "\n";
      return 1;
    }
  }
  std::cerr << "echo_server: serving on port " << port << "\n";
  while (g_stop == 0)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  server->Shutdown();
  return 0;
}

}  // namespace
}  // namespace vte

int main(int argc, char** argv) { return vte::Main(argc, argv); }
