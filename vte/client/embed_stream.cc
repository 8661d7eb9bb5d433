#include "vte/client/embed_stream.h"

#include "absl/strings/str_cat.h"
#include "vte/serving/grpc_status.h"

namespace vte::client {

absl::StatusOr<std::unique_ptr<EmbedStream>> EmbedStream::Open(
    const VteClient& client, const Options& options) {
  auto s = std::make_unique<EmbedStream>(Key(), options);
  s->stream_ = client.stub().StreamEmbed(&s->context_);
  s->next_update_ = options.update_every;
  v1::StreamEmbedRequest first;
  first.mutable_model_spec()->set_name(options.model);
  first.mutable_model_spec()->set_version(options.version);
  first.set_update_every(options.update_every);
  first.set_with_ood_score(options.with_ood_score);
  if (!s->stream_->Write(first)) return s->Failed();
  return s;
}

EmbedStream::~EmbedStream() {
  if (!done_) Cancel();
}

absl::Status EmbedStream::Failed() {
  done_ = true;
  stream_->WritesDone();
  v1::StreamEmbedResponse ignored;
  while (stream_->Read(&ignored)) {
  }
  absl::Status s = serving::FromGrpcStatus(stream_->Finish());
  if (s.ok()) return absl::InternalError("the stream ended early");
  return s;
}

absl::StatusOr<std::optional<v1::StreamEmbedResponse>> EmbedStream::Send(
    absl::Span<const float> observations, absl::Span<const float> actions,
    int64_t steps) {
  if (done_) return absl::FailedPreconditionError("the stream is closed");
  v1::StreamEmbedRequest m;
  m.set_steps(steps);
  m.mutable_observations()->Add(observations.begin(), observations.end());
  m.mutable_actions()->Add(actions.begin(), actions.end());
  if (!stream_->Write(m)) return Failed();
  steps_ += steps;
  if (steps_ < next_update_) return std::nullopt;
  next_update_ = (steps_ / options_.update_every + 1) * options_.update_every;
  v1::StreamEmbedResponse update;
  if (!stream_->Read(&update)) return Failed();
  return update;
}

absl::StatusOr<v1::StreamEmbedResponse> EmbedStream::Close() {
  if (done_) return absl::FailedPreconditionError("the stream is closed");
  done_ = true;
  stream_->WritesDone();
  v1::StreamEmbedResponse update, last;
  bool any = false;
  while (stream_->Read(&update)) {
    last = update;
    any = true;
  }
  absl::Status s = serving::FromGrpcStatus(stream_->Finish());
  if (!s.ok()) return s;
  if (!any || !last.final()) {
    return absl::FailedPreconditionError(
        absl::StrCat("no final update (", steps_, " steps sent)"));
  }
  return last;
}

void EmbedStream::Cancel() {
  done_ = true;
  context_.TryCancel();
  stream_->Finish().ok();  // CANCELLED
}

}  // namespace vte::client
