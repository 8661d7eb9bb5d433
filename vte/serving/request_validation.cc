#include "vte/serving/request_validation.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace vte::serving {
namespace {

std::string DescribeValue(float x) {
  if (std::isnan(x)) return "NaN";
  return x > 0 ? "+infinity" : "-infinity";
}

// "<field>[i]: NaN (row r, column c)" for the first non-finite value.
absl::Status CheckFinite(absl::string_view field,
                         absl::Span<const float> values, int64_t row_width,
                         absl::string_view row_name) {
  int64_t bad = FirstNonFinite(values);
  if (bad < 0) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(
      field, "[", bad, "]: ", DescribeValue(values[bad]), " (", row_name, " ",
      bad / row_width, ", dimension ", bad % row_width, ")"));
}

}  // namespace

int64_t FirstNonFinite(absl::Span<const float> values) {
  // branch-free scan first; the position only when something is wrong
  bool all_finite = true;
  for (float x : values) all_finite &= std::isfinite(x);
  if (all_finite) return -1;
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) return static_cast<int64_t>(i);
  }
  return -1;
}

absl::Status ValidateModelSpec(const v1::ModelSpec& spec) {
  if (spec.name().empty()) {
    return absl::InvalidArgumentError(
        "model_spec.name: required (e.g. \"hopper\")");
  }
  if (spec.version() < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "model_spec.version: ", spec.version(), ", must be >= 0 (0 = latest)"));
  }
  return absl::OkStatus();
}

absl::Status ValidateTrajectories(
    const google::protobuf::RepeatedPtrField<v1::Trajectory>& trajectories,
    const v1::ModelManifest& manifest, const v1::ServerLimits& limits,
    absl::string_view field, std::vector<TrajectoryInput>* views) {
  views->clear();
  if (trajectories.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": empty, at least one trajectory is needed"));
  }
  if (trajectories.size() > limits.max_trajectories_per_call()) {
    return absl::ResourceExhaustedError(absl::StrCat(
        field, ": ", trajectories.size(),
        " trajectories exceed the server limit max_trajectories_per_call (",
        limits.max_trajectories_per_call(), ")"));
  }
  const int64_t obs_dim = manifest.obs_dim(), act_dim = manifest.act_dim();
  int64_t total_steps = 0;
  views->reserve(trajectories.size());
  for (int i = 0; i < trajectories.size(); ++i) {
    const v1::Trajectory& t = trajectories[i];
    const std::string at = absl::StrCat(field, "[", i, "]");
    if (t.steps() < 1) {
      return absl::InvalidArgumentError(absl::StrCat(
          at, ".steps: ", t.steps(), ", a trajectory needs at least one step"));
    }
    if (t.steps() > limits.max_steps_per_trajectory()) {
      return absl::ResourceExhaustedError(
          absl::StrCat(at, ".steps: ", t.steps(),
                       " exceeds the server limit max_steps_per_trajectory (",
                       limits.max_steps_per_trajectory(), ")"));
    }
    total_steps += t.steps();
    if (total_steps > limits.max_total_steps_per_call()) {
      return absl::ResourceExhaustedError(
          absl::StrCat(field, ": more than ", limits.max_total_steps_per_call(),
                       " steps in one call (server limit "
                       "max_total_steps_per_call), reached at ",
                       at));
    }
    if (t.observations_size() != t.steps() * obs_dim) {
      return absl::InvalidArgumentError(
          absl::StrCat(at, ".observations: ", t.observations_size(),
                       " values, expected steps (", t.steps(), ") x obs_dim (",
                       obs_dim, ") = ", t.steps() * obs_dim));
    }
    if (t.actions_size() != t.steps() * act_dim) {
      return absl::InvalidArgumentError(absl::StrCat(
          at, ".actions: ", t.actions_size(), " values, expected steps (",
          t.steps(), ") x act_dim (", act_dim, ") = ", t.steps() * act_dim));
    }
    absl::Span<const float> obs(t.observations().data(), t.observations_size());
    absl::Span<const float> act(t.actions().data(), t.actions_size());
    if (auto s = CheckFinite(absl::StrCat(at, ".observations"), obs, obs_dim,
                             "step");
        !s.ok()) {
      return s;
    }
    if (auto s =
            CheckFinite(absl::StrCat(at, ".actions"), act, act_dim, "step");
        !s.ok()) {
      return s;
    }
    // only GCPC reads rewards (its goal token is the return); every other
    // encoder ignores them
    absl::Span<const float> rewards;
    if (manifest.encoder() == v1::ModelManifest::GCPC) {
      if (t.rewards_size() != t.steps()) {
        return absl::InvalidArgumentError(
            absl::StrCat(at, ".rewards: ", t.rewards_size(),
                         " values, expected steps (", t.steps(),
                         "): a GCPC model needs each step's reward (its goal "
                         "token is the return)"));
      }
      rewards = absl::MakeConstSpan(t.rewards().data(), t.rewards_size());
      if (auto s =
              CheckFinite(absl::StrCat(at, ".rewards"), rewards, 1, "step");
          !s.ok()) {
        return s;
      }
    }
    views->push_back(TrajectoryInput{obs, act, t.steps(), rewards});
  }
  return absl::OkStatus();
}

absl::Status ValidateEmbeddings(const v1::EmbeddingList& e,
                                const v1::ModelManifest& manifest,
                                const v1::ServerLimits& limits,
                                absl::string_view field) {
  const int64_t dim = manifest.embedding_dim();
  if (e.count() < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ".count: ", e.count(), ", at least one embedding is needed"));
  }
  if (e.count() > limits.max_states_per_call()) {
    return absl::ResourceExhaustedError(
        absl::StrCat(field, ".count: ", e.count(),
                     " exceeds the server limit max_states_per_call (",
                     limits.max_states_per_call(), ")"));
  }
  if (e.values_size() != int64_t{e.count()} * dim) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ".values: ", e.values_size(), " values, expected count (",
        e.count(), ") x embedding_dim (", dim,
        ") = ", int64_t{e.count()} * dim));
  }
  return CheckFinite(absl::StrCat(field, ".values"),
                     absl::MakeConstSpan(e.values().data(), e.values_size()),
                     dim, "embedding");
}

absl::Status ValidateActRequest(const v1::ActRequest& r,
                                const v1::ModelManifest& manifest,
                                const v1::ServerLimits& limits,
                                bool* broadcast) {
  const int64_t obs_dim = manifest.obs_dim(), dim = manifest.embedding_dim();
  const int64_t n = r.num_states();
  if (n < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("num_states: ", n, ", at least one state is needed"));
  }
  if (n > limits.max_states_per_call()) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "num_states: ", n, " exceeds the server limit max_states_per_call (",
        limits.max_states_per_call(), ")"));
  }
  if (r.states_size() != n * obs_dim) {
    return absl::InvalidArgumentError(absl::StrCat(
        "states: ", r.states_size(), " values, expected num_states (", n,
        ") x obs_dim (", obs_dim, ") = ", n * obs_dim));
  }
  if (r.embeddings_size() == n * dim) {
    *broadcast = false;
  } else if (r.embeddings_size() == dim) {
    *broadcast = true;
  } else {
    return absl::InvalidArgumentError(
        absl::StrCat("embeddings: ", r.embeddings_size(),
                     " values, expected num_states (", n, ") x embedding_dim (",
                     dim, ") = ", n * dim, " or one embedding (", dim, ")"));
  }
  if (auto s = CheckFinite(
          "states", absl::MakeConstSpan(r.states().data(), r.states_size()),
          obs_dim, "state");
      !s.ok()) {
    return s;
  }
  return CheckFinite(
      "embeddings",
      absl::MakeConstSpan(r.embeddings().data(), r.embeddings_size()), dim,
      "embedding");
}

absl::Status ValidateSearchK(int32_t k, const v1::ServerLimits& limits) {
  if (k < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("k: ", k, ", at least one neighbour must be asked for"));
  }
  if (k > limits.max_search_k()) {
    return absl::ResourceExhaustedError(
        absl::StrCat("k: ", k, " exceeds the server limit max_search_k (",
                     limits.max_search_k(), ")"));
  }
  return absl::OkStatus();
}

absl::Status ValidateStreamStart(const v1::StreamEmbedRequest& first,
                                 const v1::ServerLimits& limits) {
  if (auto s = ValidateModelSpec(first.model_spec()); !s.ok()) return s;
  if (first.update_every() < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("update_every: ", first.update_every(),
                     ", must be >= 1 (set it in the stream's first message)"));
  }
  if (first.update_every() > limits.max_steps_per_trajectory()) {
    return absl::ResourceExhaustedError(
        absl::StrCat("update_every: ", first.update_every(),
                     " exceeds the server limit max_steps_per_trajectory (",
                     limits.max_steps_per_trajectory(), ")"));
  }
  return absl::OkStatus();
}

absl::Status ValidateStreamSteps(const v1::StreamEmbedRequest& m,
                                 const v1::ModelManifest& manifest,
                                 const v1::ServerLimits& limits,
                                 int64_t steps_so_far) {
  const int64_t obs_dim = manifest.obs_dim(), act_dim = manifest.act_dim();
  if (m.steps() < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("steps: ", m.steps(), ", must be >= 0"));
  }
  if (m.steps() > limits.max_steps_per_trajectory() - steps_so_far) {
    return absl::ResourceExhaustedError(
        absl::StrCat("steps: ", m.steps(), " more after ", steps_so_far,
                     " exceed the server limit max_steps_per_trajectory (",
                     limits.max_steps_per_trajectory(), ")"));
  }
  if (m.observations_size() != m.steps() * obs_dim) {
    return absl::InvalidArgumentError(absl::StrCat(
        "observations: ", m.observations_size(), " values, expected steps (",
        m.steps(), ") x obs_dim (", obs_dim, ") = ", m.steps() * obs_dim));
  }
  if (m.actions_size() != m.steps() * act_dim) {
    return absl::InvalidArgumentError(absl::StrCat(
        "actions: ", m.actions_size(), " values, expected steps (", m.steps(),
        ") x act_dim (", act_dim, ") = ", m.steps() * act_dim));
  }
  if (auto s = CheckFinite(
          "observations",
          absl::MakeConstSpan(m.observations().data(), m.observations_size()),
          obs_dim, "step");
      !s.ok()) {
    return s;
  }
  return CheckFinite("actions",
                     absl::MakeConstSpan(m.actions().data(), m.actions_size()),
                     act_dim, "step");
}

}  // namespace vte::serving
