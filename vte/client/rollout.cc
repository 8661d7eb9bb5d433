#include "vte/client/rollout.h"

#include "absl/strings/str_cat.h"
#include "vte/client/embed_stream.h"

namespace vte::client {

absl::StatusOr<RolloutEpisode> RunEpisode(const VteClient& client, Env& env,
                                          absl::Span<const float> embedding,
                                          const RolloutOptions& options,
                                          uint64_t seed) {
  const EnvSpec& spec = env.spec();
  const int limit =
      options.max_steps > 0 ? options.max_steps : spec.max_episode_steps;
  RolloutEpisode ep;
  ep.seed = seed;
  v1::ActRequest request;
  request.mutable_model_spec()->set_name(options.model);
  request.mutable_model_spec()->set_version(options.version);
  request.set_num_states(1);
  request.set_sample(options.sample);
  request.mutable_embeddings()->Add(embedding.begin(), embedding.end());
  std::vector<double> action(spec.act_dim);

  std::unique_ptr<EmbedStream> stream;
  if (options.stream_every > 0) {
    EmbedStream::Options so;
    so.model = options.model;
    so.version = options.version;
    so.update_every = options.stream_every;
    auto opened = EmbedStream::Open(client, so);
    if (!opened.ok()) return opened.status();
    stream = *std::move(opened);
  }

  env.Reset(seed);
  for (int t = 0; t < limit; ++t) {
    absl::Span<const double> obs = env.observation();
    request.clear_states();
    for (double x : obs) request.add_states(static_cast<float>(x));
    // splitmix-style mix of (seed, t)
    uint64_t z = seed + 0x9e3779b97f4a7c15ULL * static_cast<uint64_t>(t + 1);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    request.set_seed(z ^ (z >> 27));
    auto answer = client.Act(request);
    if (!answer.ok()) {
      return absl::Status(
          answer.status().code(),
          absl::StrCat("Act at step ", t, ": ", answer.status().message()));
    }
    if (answer->actions_size() != spec.act_dim) {
      return absl::InternalError(
          absl::StrCat("Act answered ", answer->actions_size(),
                       " values, expected act_dim ", spec.act_dim));
    }
    ep.model_version = answer->model_spec().version();
    for (int i = 0; i < spec.act_dim; ++i) action[i] = answer->actions(i);
    ep.observations.insert(ep.observations.end(), request.states().begin(),
                           request.states().end());
    ep.actions.insert(ep.actions.end(), answer->actions().begin(),
                      answer->actions().end());

    if (stream != nullptr) {
      auto update = stream->Send(
          absl::MakeConstSpan(request.states().data(), request.states_size()),
          absl::MakeConstSpan(answer->actions().data(), answer->actions_size()),
          1);
      if (!update.ok()) {
        return absl::Status(update.status().code(),
                            absl::StrCat("StreamEmbed at step ", t, ": ",
                                         update.status().message()));
      }
      if (update->has_value() && options.on_stream_update)
        options.on_stream_update(**update);
    }

    auto step = env.Step(action);
    if (!step.ok()) return step.status();
    for (double x : env.observation())
      ep.next_observations.push_back(static_cast<float>(x));
    ep.rewards.push_back(static_cast<float>(step->reward));
    ep.ret += step->reward;
    ++ep.length;
    const bool truncated =
        step->truncated || (!step->terminated && t + 1 == limit);
    ep.terminals.push_back(step->terminated ? 1 : 0);
    ep.timeouts.push_back(truncated ? 1 : 0);
    if (step->terminated || truncated) {
      ep.terminated = step->terminated;
      break;
    }
  }
  if (stream != nullptr) {
    auto last = stream->Close();
    if (!last.ok()) {
      return absl::Status(
          last.status().code(),
          absl::StrCat("StreamEmbed at the end: ", last.status().message()));
    }
    ep.final_stream_update = *last;
    if (options.on_stream_update) options.on_stream_update(*last);
  }
  return ep;
}

}  // namespace vte::client
