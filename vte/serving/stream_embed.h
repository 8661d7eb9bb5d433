// StreamEmbed: the per-stream state of live trajectories and the registry
// that bounds and reaps them.
//
// A stream is one ServerBidiReactor. It does one thing at a time: wait for
// the client's next message, or compute an update on the inference pool,
// or write it; so at most one read or write is ever outstanding and the
// reactor needs no queue. Every update recomputes the embedding of all
// the steps so far (LOVE's bidirectional GRU and the transformer's mean
// over all steps leave no exact incremental path), except that it reuses
// the previous update when the steps the encoder sees did not change
// (Bundle::EncodedSteps: a step off the time stride, or past max_steps),
// which is exact.
//
// The registry admits at most streaming.max_streams streams, and at most
// streaming.max_streams_per_peer from one client address (the peer's IP,
// whatever its port; the next is refused with RESOURCE_EXHAUSTED). Its
// reaper thread closes with DEADLINE_EXCEEDED a stream whose first message
// has not come streaming.first_message_timeout_seconds after it opened,
// and one that waited longer than streaming.idle_timeout_seconds for its
// client's next message. A stream gives its admission slot back when it
// finishes, before its status reaches the client, so a client that saw
// its stream end can open the next one at once; its state is freed in
// OnDone, which gRPC calls once the stream finished, the client dropped
// or was cancelled.
#ifndef VTE_SERVING_STREAM_EMBED_H_
#define VTE_SERVING_STREAM_EMBED_H_

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

#include "absl/container/flat_hash_map.h"
#include "absl/container/flat_hash_set.h"
#include "absl/time/time.h"

namespace vte::serving {

class VteServiceImpl;
class StreamEmbedReactor;

class StreamRegistry {
 public:
  // `service` must outlive the registry.
  explicit StreamRegistry(const VteServiceImpl* service);
  // Stops the reaper. Every stream must have ended (the gRPC server waited).
  ~StreamRegistry();
  StreamRegistry(const StreamRegistry&) = delete;
  StreamRegistry& operator=(const StreamRegistry&) = delete;

  // The reactor of a new stream (owned by gRPC until its OnDone).
  grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* Open(
      grpc::CallbackServerContext* context);

  int64_t open_streams() const;

 private:
  friend class StreamEmbedReactor;
  // A finished stream's admission slot (once per admitted stream), and its
  // place in the count of its client address `peer`.
  void Release(const std::string& peer);
  void Remove(StreamEmbedReactor* stream);
  void ReaperMain();

  const VteServiceImpl* service_;
  const absl::Duration idle_timeout_;
  const absl::Duration first_message_timeout_;
  mutable std::mutex mu_;
  std::condition_variable wake_;
  absl::flat_hash_set<StreamEmbedReactor*> streams_;  // guarded by mu_
  std::atomic<int64_t> admitted_{0};  // admitted and not finished
  bool stopping_ = false;             // guarded by mu_
  // Admitted and not finished, by client address. Taken after mu_ when
  // both are (Release runs under mu_ when the reaper closes a stream).
  std::mutex peers_mu_;
  absl::flat_hash_map<std::string, int> per_peer_;  // guarded by peers_mu_
  std::thread reaper_;
};

}  // namespace vte::serving

#endif  // VTE_SERVING_STREAM_EMBED_H_
