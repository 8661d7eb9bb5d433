#include "vte/train/checkpoint_folder.h"

#include <torch/torch.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "absl/strings/str_format.h"
#include "vte/util/file_util.h"

namespace vte {
namespace {
namespace fs = std::filesystem;
}  // namespace

std::string StepName(const char* prefix, int64_t step, const char* suffix) {
  return absl::StrFormat("%s-%010d%s", prefix, step, suffix);
}

absl::Status AddFileDigest(const std::string& dir, const std::string& name,
                           FileDigests* files) {
  VTE_ASSIGN_OR_RETURN(std::string bytes, ReadFile(dir + "/" + name));
  auto* d = files->Add();
  d->set_name(name);
  d->set_size(static_cast<int64_t>(bytes.size()));
  d->set_fnv1a64(Fnv1a64(bytes));
  return absl::OkStatus();
}

absl::Status VerifyFileDigests(const std::string& dir,
                               const FileDigests& files) {
  if (files.empty()) {
    return absl::DataLossError(absl::StrCat(dir, ": no file digests"));
  }
  for (const auto& f : files) {
    VTE_RETURN_IF_ERROR(
        VerifyFileDigest(dir + "/" + f.name(), f.size(), f.fnv1a64()));
  }
  return absl::OkStatus();
}

std::vector<std::string> CheckpointDirsNewestFirst(const std::string& out_dir) {
  std::vector<std::string> dirs;
  std::error_code ec;
  for (const auto& e :
       fs::directory_iterator(fs::path(out_dir) / "checkpoints", ec)) {
    const std::string name = e.path().filename().string();
    if (e.is_directory() && name.rfind("ckpt-", 0) == 0 &&
        name.find(".tmp") == std::string::npos) {
      dirs.push_back(e.path().string());
    }
  }
  std::sort(dirs.rbegin(), dirs.rend());
  return dirs;
}

std::string CheckpointDir(const std::string& out_dir, int64_t step) {
  return out_dir + "/checkpoints/" + StepName("ckpt", step);
}

absl::StatusOr<std::string> BeginCheckpoint(const std::string& out_dir,
                                            int64_t step) {
  const std::string tmp = CheckpointDir(out_dir, step) + ".tmp";
  std::error_code ec;
  fs::remove_all(tmp, ec);
  VTE_RETURN_IF_ERROR(MakeDirectories(tmp));
  return tmp;
}

absl::StatusOr<std::string> FinishCheckpoint(const std::string& out_dir,
                                             int64_t step, int keep) {
  const std::string final_dir = CheckpointDir(out_dir, step);
  std::error_code ec;
  fs::remove_all(final_dir, ec);
  VTE_RETURN_IF_ERROR(CommitTemporaryFile(final_dir + ".tmp", final_dir));
  const auto dirs = CheckpointDirsNewestFirst(out_dir);
  for (size_t i = static_cast<size_t>(std::max(keep, 1)); i < dirs.size(); ++i)
    fs::remove_all(dirs[i], ec);
  return final_dir;
}

void ToProto(const Rng::State& s, vte::v1::RngState* p) {
  p->clear_words();
  for (uint64_t w : s.s) p->add_words(w);
  p->set_has_spare_normal(s.has_spare_normal);
  p->set_spare_normal(s.spare_normal);
}

Rng::State FromProto(const vte::v1::RngState& p) {
  Rng::State s{};
  for (int i = 0; i < 4 && i < p.words_size(); ++i) s.s[i] = p.words(i);
  s.has_spare_normal = p.has_spare_normal();
  s.spare_normal = p.spare_normal();
  return s;
}

absl::Status RefuseToOverwrite(const std::string& out_dir, bool has_checkpoint,
                               bool resume) {
  if (!has_checkpoint || resume) return absl::OkStatus();
  return absl::FailedPreconditionError(
      absl::StrCat(out_dir,
                   " already holds checkpoints; pass --resume to continue, "
                   "or use a new --out"));
}

std::string GeneratorState(at::Generator& gen) {
  auto t = gen.get_state();
  return std::string(reinterpret_cast<const char*>(t.data_ptr<uint8_t>()),
                     t.numel());
}

void SetGeneratorState(at::Generator& gen, const std::string& bytes) {
  auto t = torch::empty({static_cast<int64_t>(bytes.size())}, torch::kUInt8);
  std::memcpy(t.data_ptr<uint8_t>(), bytes.data(), bytes.size());
  gen.set_state(t);
}

void ToProto(const LocomotionEnv::SimState& s, vte::v1::EnvState* p) {
  *p->mutable_qpos() = {s.qpos.begin(), s.qpos.end()};
  *p->mutable_qvel() = {s.qvel.begin(), s.qvel.end()};
  *p->mutable_act() = {s.act.begin(), s.act.end()};
  *p->mutable_qacc_warmstart() = {s.qacc_warmstart.begin(),
                                  s.qacc_warmstart.end()};
  *p->mutable_ctrl() = {s.ctrl.begin(), s.ctrl.end()};
  *p->mutable_observation() = {s.observation.begin(), s.observation.end()};
  p->set_time(s.time);
  p->set_elapsed_steps(s.elapsed_steps);
  p->set_episode_open(s.episode_open);
  ToProto(s.rng, p->mutable_rng());
}

LocomotionEnv::SimState FromProto(const vte::v1::EnvState& p) {
  LocomotionEnv::SimState s;
  s.qpos.assign(p.qpos().begin(), p.qpos().end());
  s.qvel.assign(p.qvel().begin(), p.qvel().end());
  s.act.assign(p.act().begin(), p.act().end());
  s.qacc_warmstart.assign(p.qacc_warmstart().begin(), p.qacc_warmstart().end());
  s.ctrl.assign(p.ctrl().begin(), p.ctrl().end());
  s.observation.assign(p.observation().begin(), p.observation().end());
  s.time = p.time();
  s.elapsed_steps = p.elapsed_steps();
  s.episode_open = p.episode_open();
  s.rng = FromProto(p.rng());
  return s;
}

}  // namespace vte
