// The client side of StreamEmbed: a live trajectory whose steps are sent as
// they happen, with the server's update read back whenever one is due (the
// server answers after the message that brings the step count to the next
// multiple of update_every, and once more after Close).
//
// Not thread-safe (one writer, one reader: the caller's thread).
#ifndef VTE_CLIENT_EMBED_STREAM_H_
#define VTE_CLIENT_EMBED_STREAM_H_

#include <grpcpp/grpcpp.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "vte/client/vte_client.h"

namespace vte::client {

class EmbedStream {
  struct Key {
    explicit Key() = default;
  };

 public:
  struct Options {
    std::string model;
    int64_t version = 0;
    int update_every = 1;
    bool with_ood_score = false;
  };
  // Opens the stream and sends the first message (the model and k). The
  // stream has no deadline: the server's idle timeout bounds it.
  static absl::StatusOr<std::unique_ptr<EmbedStream>> Open(
      const VteClient& client, const Options& options);
  ~EmbedStream();  // cancels a stream that was not closed

  // Sends `steps` steps (row-major observations and actions); returns the
  // update they made due, if any.
  absl::StatusOr<std::optional<v1::StreamEmbedResponse>> Send(
      absl::Span<const float> observations, absl::Span<const float> actions,
      int64_t steps);
  // Half-closes and returns the final update (the whole trajectory); the
  // stream's status if the server ended it otherwise. At most once.
  absl::StatusOr<v1::StreamEmbedResponse> Close();
  // Drops the stream (the server frees its state).
  void Cancel();

  int64_t steps() const { return steps_; }

  // Use Open.
  EmbedStream(Key, const Options& options) : options_(options) {}

 private:
  // The status the server ended the stream with.
  absl::Status Failed();

  Options options_;
  grpc::ClientContext context_;
  std::unique_ptr<
      grpc::ClientReaderWriter<v1::StreamEmbedRequest, v1::StreamEmbedResponse>>
      stream_;
  int64_t steps_ = 0, next_update_ = 0;
  bool done_ = false;
};

}  // namespace vte::client

#endif  // VTE_CLIENT_EMBED_STREAM_H_
