// Checks of request messages against the answering model's manifest and the
// server's limits, done before any tensor is built. Every error names the
// field (`trajectories[3].observations: 32 values, expected steps (3) x
// obs_dim (11) = 33`) and carries the code the API promises:
//   INVALID_ARGUMENT    wrong sizes or dims, NaN or infinity, no steps, no
//                       input, a negative version
//   RESOURCE_EXHAUSTED  over a server limit (steps per trajectory,
//                       trajectories, states or total steps per call)
// On success the views point into the request, which must outlive them.
#ifndef VTE_SERVING_REQUEST_VALIDATION_H_
#define VTE_SERVING_REQUEST_VALIDATION_H_

#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"
#include "google/protobuf/repeated_field.h"
#include "vte/serving/servable.h"
#include "vte/v1/model_manifest.pb.h"
#include "vte/v1/server_config.pb.h"
#include "vte/v1/vte_service.pb.h"

namespace vte::serving {

// model_spec present with a name, version >= 0.
absl::Status ValidateModelSpec(const v1::ModelSpec& spec);

// `field` prefixes the messages ("trajectories", "trajectories.trajectories").
// Rewards are checked (steps values, finite) and passed on only for a GCPC
// model, which needs them; they are ignored otherwise.
absl::Status ValidateTrajectories(
    const google::protobuf::RepeatedPtrField<v1::Trajectory>& trajectories,
    const v1::ModelManifest& manifest, const v1::ServerLimits& limits,
    absl::string_view field, std::vector<TrajectoryInput>* views);

// The embeddings of a Classify / PredictReturn request.
absl::Status ValidateEmbeddings(const v1::EmbeddingList& embeddings,
                                const v1::ModelManifest& manifest,
                                const v1::ServerLimits& limits,
                                absl::string_view field);

// An Act request; `*broadcast` is set when one embedding conditions every
// state.
absl::Status ValidateActRequest(const v1::ActRequest& request,
                                const v1::ModelManifest& manifest,
                                const v1::ServerLimits& limits,
                                bool* broadcast);

// SearchRequest.k against limits.max_search_k.
absl::Status ValidateSearchK(int32_t k, const v1::ServerLimits& limits);

// The first message of a StreamEmbed stream: model_spec and update_every.
absl::Status ValidateStreamStart(const v1::StreamEmbedRequest& first,
                                 const v1::ServerLimits& limits);

// The steps of one StreamEmbed message, given `steps_so_far` before it.
absl::Status ValidateStreamSteps(const v1::StreamEmbedRequest& message,
                                 const v1::ModelManifest& manifest,
                                 const v1::ServerLimits& limits,
                                 int64_t steps_so_far);

// The index of the first non-finite value in `values`, or -1.
int64_t FirstNonFinite(absl::Span<const float> values);

}  // namespace vte::serving

#endif  // VTE_SERVING_REQUEST_VALIDATION_H_
