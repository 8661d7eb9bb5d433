#include "vte/report/imitation_summary.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <map>
#include <optional>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "vte/env/tasks.h"
#include "vte/report/paper_numbers.h"
#include "vte/util/csv_writer.h"

namespace vte {
namespace {

namespace fs = std::filesystem;

// A task's column: its alias (the record folders' prefix), id and title.
struct EnvColumn {
  std::string name, id, title;
};

// Position of an alias in the task registry; -1 if it names no task.
int RegistryIndex(const std::string& env) {
  const std::vector<std::string> ids = EnvIds();
  for (size_t i = 0; i < ids.size(); ++i)
    if (env == ShortEnvName(ids[i])) return static_cast<int>(i);
  return -1;
}

struct MeanStd {
  double mean = 0, std = 0;
};

MeanStd Summarise(const std::vector<double>& v) {
  MeanStd s;
  if (v.empty()) return s;
  for (double x : v) s.mean += x / v.size();
  for (double x : v) s.std += (x - s.mean) * (x - s.mean) / v.size();
  s.std = std::sqrt(s.std);
  return s;
}

// The learners a method name may end with, in table order: behaviour
// cloning on the frozen embeddings (20k steps; with model selection on
// validation demonstrations; 100k steps), IQ-Learn (its final actor; the
// actor chosen on validation demonstrations), VTE's own decoder.
struct Learner {
  const char* suffix;
  const char* name;
};
constexpr Learner kLearners[] = {
    {"bc", "behaviour cloning"},
    {"bcsel", "behaviour cloning, selected on validation demos"},
    {"bc100k", "behaviour cloning, 100k steps"},
    {"iq", "conditional IQ-Learn"},
    {"iqsel", "conditional IQ-Learn, selected on validation demos"},
    {"decoder", "VTE decoder (joint)"},
};

// Position of a learner suffix in kLearners; -1 if it is none of them.
int LearnerIndex(const std::string& suffix) {
  for (int i = 0; i < static_cast<int>(std::size(kLearners)); ++i)
    if (suffix == kLearners[i].suffix) return i;
  return -1;
}

// A method name "<conditioning>-<learner>" split at its learner suffix;
// learner -1 (and the whole name as conditioning) without a known one.
struct ParsedMethod {
  std::string conditioning;
  int learner = -1;
};
ParsedMethod ParseMethod(const std::string& method) {
  const size_t dash = method.rfind('-');
  const int learner =
      dash == std::string::npos ? -1 : LearnerIndex(method.substr(dash + 1));
  if (learner < 0) return {method, -1};
  return {method.substr(0, dash), learner};
}

// Conditioning and learner name of a method.
std::pair<std::string, std::string> SplitMethod(const std::string& method) {
  const ParsedMethod p = ParseMethod(method);
  return {p.conditioning, p.learner < 0 ? "" : kLearners[p.learner].name};
}

// The paper's imitation error (%) of a conditioning on a task.
std::optional<MeanStd> PaperError(const vte::v1::PaperNumbers& paper,
                                  const std::string& conditioning,
                                  const std::string& env_id) {
  const vte::v1::PaperEnvNumbers* env = PaperFiguresFor(paper, env_id);
  const vte::v1::PaperMethodNumbers* m =
      env == nullptr ? nullptr : PaperFiguresFor(*env, conditioning);
  if (m == nullptr || !m->has_imitation_error_pct()) return std::nullopt;
  return MeanStd{m->imitation_error_pct().mean(),
                 m->imitation_error_pct().std()};
}

// "a +- b / c +- d / e +- f" of level returns ("a / b / c" without spread).
std::string LevelReturns(
    const google::protobuf::RepeatedPtrField<vte::v1::PaperMeanStd>& levels,
    bool with_std) {
  std::vector<std::string> parts;
  for (const auto& l : levels) {
    parts.push_back(with_std
                        ? absl::StrFormat("%.0f +- %.0f", l.mean(), l.std())
                        : absl::StrFormat("%.0f", l.mean()));
  }
  return absl::StrJoin(parts, " / ");
}

// Table order: VTE first, then the baselines; per conditioning the
// learners in kLearners order.
std::pair<int, int> MethodRank(const std::string& method) {
  constexpr const char* kOrder[] = {"vte",           "vte-mlp", "known-abl",
                                    "skill-pooling", "gcpc",    "gcpc-nr"};
  const ParsedMethod p = ParseMethod(method);
  int rank = std::size(kOrder);
  for (int i = 0; i < static_cast<int>(std::size(kOrder)); ++i)
    if (p.conditioning == kOrder[i]) rank = i;
  return {rank,
          p.learner < 0 ? static_cast<int>(std::size(kLearners)) : p.learner};
}

// The table's columns, in registry order: the tasks with a record or with
// the paper's imitation figures.
std::vector<EnvColumn> TableColumns(const std::vector<ImitationRecord>& records,
                                    const vte::v1::PaperNumbers& paper) {
  std::vector<EnvColumn> out;
  for (const std::string& id : EnvIds()) {
    const std::string name = ShortEnvName(id);
    bool wanted = std::any_of(records.begin(), records.end(),
                              [&](const auto& r) { return r.env == name; });
    if (const auto* env = PaperFiguresFor(paper, id)) {
      for (const auto& m : env->methods())
        wanted = wanted || m.has_imitation_error_pct();
    }
    if (wanted) out.push_back({name, id, id.substr(0, id.find('-'))});
  }
  return out;
}

absl::StatusOr<ImitationRecord::TrainingCost> ReadTrainingCost(
    const std::string& path) {
  auto table = CsvWriter::Read(path);
  if (!table.ok()) return table.status();
  const int step = table->Column("step"), wall = table->Column("wall_seconds"),
            cpu = table->Column("update_cpu_ms");
  if (step < 0 || wall < 0 || cpu < 0 || table->rows.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        path,
        ": not a training log (step, wall_seconds, update_cpu_ms and at "
        "least one row)"));
  }
  ImitationRecord::TrainingCost c;
  c.steps = static_cast<int64_t>(table->rows.back()[step]);
  c.wall_seconds = table->rows.back()[wall];
  int timed = 0;
  for (const auto& row : table->rows) {
    if (row[cpu] <= 0) continue;  // a window without updates
    c.update_cpu_ms += row[cpu];
    ++timed;
  }
  if (timed > 0) c.update_cpu_ms /= timed;
  return c;
}

std::string StepCount(int64_t steps) {
  if (steps % 1000000 == 0) return absl::StrCat(steps / 1000000, "M");
  if (steps % 1000 == 0) return absl::StrCat(steps / 1000, "k");
  return absl::StrCat(steps);
}

}  // namespace

absl::StatusOr<std::vector<ImitationRecord>> ReadImitationRecords(
    const std::string& dir) {
  std::vector<ImitationRecord> out;
  std::error_code ec;
  fs::directory_iterator it(dir, ec);
  if (ec) {
    return absl::NotFoundError(
        absl::StrCat("cannot list ", dir, ": ", ec.message()));
  }
  for (const fs::directory_entry& entry : it) {
    if (!entry.is_directory()) continue;
    const std::string name = entry.path().filename().string();
    const size_t dot = name.find('.');
    ImitationRecord r;
    if (dot != std::string::npos) {
      r.env = name.substr(0, dot);
      r.method = name.substr(dot + 1);
    }
    if (RegistryIndex(r.env) < 0 || r.method.empty()) {
      std::vector<std::string> names;
      for (const std::string& id : EnvIds()) names.push_back(ShortEnvName(id));
      return absl::InvalidArgumentError(absl::StrCat(
          entry.path().string(),
          ": a record folder is named <env>.<method> with env one of ",
          absl::StrJoin(names, ", ")));
    }
    const std::string csv = (entry.path() / "imitation.csv").string();
    auto table = CsvWriter::Read(csv);
    if (!table.ok()) return table.status();
    const int level = table->Column("level"),
              demo = table->Column("demo_return"),
              ret = table->Column("return"), error = table->Column("error");
    if (level < 0 || demo < 0 || ret < 0 || error < 0 || table->rows.empty()) {
      return absl::InvalidArgumentError(absl::StrCat(
          csv,
          ": not an imitation-eval table (level, demo_return, return, "
          "error and at least one row)"));
    }
    for (const auto& row : table->rows) {
      r.level.push_back(static_cast<int>(row[level]));
      r.demo_return.push_back(row[demo]);
      r.ret.push_back(row[ret]);
      r.error.push_back(row[error]);
    }
    const fs::path log = entry.path() / "training_eval.csv";
    if (fs::exists(log)) {
      auto cost = ReadTrainingCost(log.string());
      if (!cost.ok()) return cost.status();
      r.training = *cost;
    }
    out.push_back(std::move(r));
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return std::make_pair(a.method, RegistryIndex(a.env)) <
           std::make_pair(b.method, RegistryIndex(b.env));
  });
  return out;
}

std::string ImitationSummaryMarkdown(
    const std::vector<ImitationRecord>& records,
    const vte::v1::PaperNumbers& paper_numbers) {
  struct ByRank {
    bool operator()(const std::string& a, const std::string& b) const {
      return std::make_pair(MethodRank(a), a) <
             std::make_pair(MethodRank(b), b);
    }
  };
  const std::vector<EnvColumn> columns = TableColumns(records, paper_numbers);
  const int num_envs = static_cast<int>(columns.size());
  auto column_of = [&](const std::string& env) {
    for (int e = 0; e < num_envs; ++e)
      if (columns[e].name == env) return e;
    return -1;
  };
  std::map<std::string, std::map<int, const ImitationRecord*>, ByRank>
      by_method;
  for (const auto& r : records) by_method[r.method][column_of(r.env)] = &r;

  std::string md =
      "Generated by `vte-trainer imitation-summary` from the recorded "
      "`imitation-eval` runs in "
      "docs/imitation_runs/<env>.<method>/imitation.csv "
      "(10 deterministic episodes per held-out demonstration, 30 "
      "demonstrations). Imitation error |R_demo - R| / R_demo in %, mean +- "
      "std over episodes; the paper's number is for the same conditioning "
      "with conditional IQ-Learn. Learners: behaviour cloning = a policy "
      "cloned for 20k steps on the frozen, z-scored embeddings (or the "
      "one-hot level); selected on validation demos = cloned up to 100k "
      "steps, the length chosen on training episodes held out of the "
      "cloning; conditional IQ-Learn = the "
      "run's final actor; selected on validation demos (IQ-Learn) = of the "
      "actors the run saved every 10k steps, the one with the lowest "
      "closed-loop error on those validation episodes (iq-select); an empty "
      "cell is not measured yet.\n\n| conditioning | learner |";
  for (const auto& c : columns)
    absl::StrAppend(&md, " ", c.title, " | paper |");
  absl::StrAppend(&md, "\n|---|---|");
  for (int e = 0; e < num_envs; ++e) absl::StrAppend(&md, "---|---|");
  absl::StrAppend(&md, "\n");
  for (const auto& [method, envs] : by_method) {
    const auto [conditioning, learner] = SplitMethod(method);
    absl::StrAppend(&md, "| ", conditioning, " | ",
                    learner.empty() ? "-" : learner, " |");
    for (int e = 0; e < num_envs; ++e) {
      auto it = envs.find(e);
      if (it == envs.end()) {
        absl::StrAppend(&md, " |");
      } else {
        const MeanStd s = Summarise(it->second->error);
        absl::StrAppend(
            &md, absl::StrFormat(" %.1f +- %.1f |", 100 * s.mean, 100 * s.std));
      }
      const auto paper = PaperError(paper_numbers, conditioning, columns[e].id);
      absl::StrAppend(&md, paper ? absl::StrFormat(" %.1f +- %.1f |",
                                                   paper->mean, paper->std)
                                 : " - |");
    }
    absl::StrAppend(&md, "\n");
  }

  absl::StrAppend(&md,
                  "\nAchieved return per level (mean +- std over the level's "
                  "episodes; demonstrations: their mean return):\n\n"
                  "| env | conditioning | learner | low | medium | expert |\n"
                  "|---|---|---|---|---|---|\n");
  for (int e = 0; e < num_envs; ++e) {
    bool demos_written = false;
    for (const auto& [method, envs] : by_method) {
      auto it = envs.find(e);
      if (it == envs.end()) continue;
      const ImitationRecord& r = *it->second;
      std::vector<double> ret[3], demo[3];
      for (size_t i = 0; i < r.ret.size(); ++i) {
        if (r.level[i] < 0 || r.level[i] > 2) continue;
        ret[r.level[i]].push_back(r.ret[i]);
        demo[r.level[i]].push_back(r.demo_return[i]);
      }
      if (!demos_written) {
        absl::StrAppend(&md, "| ", columns[e].title, " | demonstrations | - |");
        for (const auto& d : demo)
          absl::StrAppend(&md, absl::StrFormat(" %.0f |", Summarise(d).mean));
        absl::StrAppend(&md, "\n");
        demos_written = true;
      }
      const auto [conditioning, learner] = SplitMethod(method);
      absl::StrAppend(&md, "| ", columns[e].title, " | ", conditioning, " | ",
                      learner.empty() ? "-" : learner, " |");
      for (const auto& x : ret) {
        const MeanStd s = Summarise(x);
        absl::StrAppend(&md, absl::StrFormat(" %.0f +- %.0f |", s.mean, s.std));
      }
      absl::StrAppend(&md, "\n");
    }
  }
  // the paper's Walker2d ablation: returns by level
  if (const auto* walker = PaperFiguresFor(paper_numbers, "Walker2d-v4")) {
    const auto* pooling = PaperFiguresFor(*walker, "skill-pooling");
    const auto* vte = PaperFiguresFor(*walker, "vte");
    if (pooling != nullptr && vte != nullptr) {
      absl::StrAppend(
          &md,
          "\nPaper, Walker2d (returns by level, docs/method.md section 7): ",
          "dataset ", LevelReturns(walker->level_returns(), false),
          "; skill pooling ", LevelReturns(pooling->level_returns(), true),
          "; VTE ", LevelReturns(vte->level_returns(), true), ".\n");
    }
  }

  std::string cost_rows;
  for (int e = 0; e < num_envs; ++e) {
    for (const auto& [method, envs] : by_method) {
      auto it = envs.find(e);
      if (it == envs.end() || !it->second->training) continue;
      const ImitationRecord::TrainingCost& c = *it->second->training;
      const auto [conditioning, learner] = SplitMethod(method);
      const MeanStd err = Summarise(it->second->error);
      absl::StrAppend(
          &cost_rows,
          absl::StrFormat(
              "| %s | %s | %s | %s | %.1f h | %.0f | %.1f ms | %.1f +- %.1f "
              "|\n",
              columns[e].title, conditioning, learner.empty() ? "-" : learner,
              StepCount(c.steps), c.wall_seconds / 3600.0,
              c.wall_seconds > 0 ? c.steps / c.wall_seconds : 0.0,
              c.update_cpu_ms, 100 * err.mean, 100 * err.std));
    }
  }
  if (!cost_rows.empty()) {
    absl::StrAppend(
        &md,
        "\nTraining cost of the runs that logged it (training_eval.csv: one "
        "torch and one OpenBLAS thread; wall time summed over all the "
        "stretches a "
        "resumed run spanned, on cores shared with other jobs; steps per "
        "wall second include the periodic evaluations; CPU per update is "
        "the mean over the evaluation windows):\n\n"
        "| env | conditioning | learner | steps | wall time | steps / wall s "
        "| CPU per update | imitation error (%) |\n"
        "|---|---|---|---|---|---|---|---|\n",
        cost_rows);
  }
  return md;
}

}  // namespace vte
