// The work of the inference RPCs (Embed, Classify, PredictReturn, Act,
// Search) as inference pool tasks. The service parses the request and
// resolves the model version; the task, on a pool worker, validates the
// request against that version's manifest and the server limits, calls the
// bundle, fills the response and finishes the call, exactly once: with the
// first error, or OK.
//
// Batching (InferencePool): the Embed calls of one version merge into one
// forward pass over all their trajectories, and the deterministic Act calls
// of one version into one pass over all their states (an embedding that
// conditions every state of a call is repeated per state); each call gets
// its own rows back. A call that fails its own validation or OOD scoring
// finishes alone with its error while the rest of the batch goes on; a
// failed forward pass fails every call in it. Sampled Act calls keep their
// own seed and run alone, as do Classify, PredictReturn and Search.
//
// Errors: the validation codes (request_validation.h); FAILED_PRECONDITION
// for an OOD score or a search the version has no calibration or index
// for; INTERNAL when the bundle throws or answers the wrong number of
// values (bundle_call.h).
//
// Threading: a task runs on one pool worker at a time. The call owns the
// request and the response and the task owns the call, so both live until
// the task finishes it.
#ifndef VTE_SERVING_INFERENCE_TASKS_H_
#define VTE_SERVING_INFERENCE_TASKS_H_

#include <memory>

#include "absl/types/span.h"
#include "vte/serving/inference_pool.h"
#include "vte/serving/model_repository.h"
#include "vte/serving/vte_service_impl.h"
#include "vte/v1/model_manifest.pb.h"
#include "vte/v1/vte_service.pb.h"

namespace vte::serving {

// The pool task that answers `request` into `response` (both owned by
// `call`) with `servable`, the version the request resolved to.
std::unique_ptr<InferencePool::Task> MakeInferenceTask(
    std::unique_ptr<VteServiceImpl::Call> call, ServableRef servable,
    const v1::EmbedRequest* request, v1::EmbedResponse* response);
std::unique_ptr<InferencePool::Task> MakeInferenceTask(
    std::unique_ptr<VteServiceImpl::Call> call, ServableRef servable,
    const v1::ClassifyRequest* request, v1::ClassifyResponse* response);
std::unique_ptr<InferencePool::Task> MakeInferenceTask(
    std::unique_ptr<VteServiceImpl::Call> call, ServableRef servable,
    const v1::PredictReturnRequest* request,
    v1::PredictReturnResponse* response);
std::unique_ptr<InferencePool::Task> MakeInferenceTask(
    std::unique_ptr<VteServiceImpl::Call> call, ServableRef servable,
    const v1::ActRequest* request, v1::ActResponse* response);
std::unique_ptr<InferencePool::Task> MakeInferenceTask(
    std::unique_ptr<VteServiceImpl::Call> call, ServableRef servable,
    const v1::SearchRequest* request, v1::SearchResponse* response);

// One trajectory's classification: the most probable of the manifest's
// levels (the first on a tie) and every level's probability.
// `probabilities` holds one value per manifest level.
void DescribeClassification(absl::Span<const float> probabilities,
                            const v1::ModelManifest& manifest,
                            v1::Classification* out);

}  // namespace vte::serving

#endif  // VTE_SERVING_INFERENCE_TASKS_H_
