#include "vte/models/task_action_box.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "vte/env/tasks.h"

namespace vte {

ActionBox TaskActionBox(absl::string_view env_id, int act_dim) {
  auto task = TaskFor(env_id);
  if (!task.ok() || task->spec.act_dim != act_dim) return {};
  return {task->spec.action_low, task->spec.action_high};
}

ActionBox ManifestActionBox(const vte::v1::ModelManifest& m) {
  return {{m.action_low().begin(), m.action_low().end()},
          {m.action_high().begin(), m.action_high().end()}};
}

void SetManifestActionBox(const ActionBox& box, vte::v1::ModelManifest* m) {
  *m->mutable_action_low() = {box.low.begin(), box.low.end()};
  *m->mutable_action_high() = {box.high.begin(), box.high.end()};
}

absl::Status CheckManifestActionBox(const vte::v1::ModelManifest& m) {
  if (m.action_low().empty() && m.action_high().empty())
    return absl::OkStatus();
  if (m.action_low_size() != m.act_dim() ||
      m.action_high_size() != m.act_dim()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "action_low / action_high: ", m.action_low_size(), " and ",
        m.action_high_size(), " entries, act_dim is ", m.act_dim()));
  }
  for (int i = 0; i < m.act_dim(); ++i) {
    if (!(m.action_low(i) < m.action_high(i)) ||
        !std::isfinite(m.action_low(i)) || !std::isfinite(m.action_high(i))) {
      return absl::InvalidArgumentError(absl::StrCat(
          "action_low[", i, "] / action_high[", i, "]: [", m.action_low(i),
          ", ", m.action_high(i), "] is not a finite interval"));
    }
  }
  return absl::OkStatus();
}

}  // namespace vte
