#include "vte/train/replay_buffer.h"

#include <cstdio>
#include <cstring>
#include <memory>

#include "absl/strings/str_cat.h"

namespace vte {
namespace {

constexpr uint64_t kMagic = 0x31425245'4C505456ULL;  // "VTPLERB1"

struct Header {
  uint64_t magic;
  int64_t capacity, size, next;
  int32_t obs_dim, act_dim, cond_dim, pad;
};

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f) std::fclose(f);
  }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

}  // namespace

ReplayBuffer::ReplayBuffer(int64_t capacity, int obs_dim, int act_dim,
                           int cond_dim)
    : capacity_(capacity),
      obs_dim_(obs_dim),
      act_dim_(act_dim),
      cond_dim_(cond_dim) {
  auto f = torch::kFloat32;
  obs_ = torch::zeros({capacity, obs_dim}, f);
  actions_ = torch::zeros({capacity, act_dim}, f);
  rewards_ = torch::zeros({capacity, 1}, f);
  next_obs_ = torch::zeros({capacity, obs_dim}, f);
  terminated_ = torch::zeros({capacity, 1}, f);
  if (cond_dim > 0) cond_ = torch::zeros({capacity, cond_dim}, f);
}

void ReplayBuffer::Add(absl::Span<const float> obs,
                       absl::Span<const float> action, float reward,
                       absl::Span<const float> next_obs, bool terminated,
                       absl::Span<const float> cond) {
  const int64_t i = next_;
  std::memcpy(obs_.data_ptr<float>() + i * obs_dim_, obs.data(),
              obs_dim_ * sizeof(float));
  std::memcpy(actions_.data_ptr<float>() + i * act_dim_, action.data(),
              act_dim_ * sizeof(float));
  rewards_.data_ptr<float>()[i] = reward;
  std::memcpy(next_obs_.data_ptr<float>() + i * obs_dim_, next_obs.data(),
              obs_dim_ * sizeof(float));
  terminated_.data_ptr<float>()[i] = terminated ? 1.0f : 0.0f;
  if (cond_dim_ > 0) {
    std::memcpy(cond_.data_ptr<float>() + i * cond_dim_, cond.data(),
                cond_dim_ * sizeof(float));
  }
  next_ = (next_ + 1) % capacity_;
  if (size_ < capacity_) ++size_;
}

const ReplayBatch& ReplayBuffer::Sample(int batch_size, Rng& rng) {
  if (!index_.defined() || index_.size(0) != batch_size) {
    index_ = torch::empty({batch_size}, torch::kInt64);
    batch_.obs = torch::empty({batch_size, obs_dim_});
    batch_.actions = torch::empty({batch_size, act_dim_});
    batch_.rewards = torch::empty({batch_size, 1});
    batch_.next_obs = torch::empty({batch_size, obs_dim_});
    batch_.terminated = torch::empty({batch_size, 1});
    if (cond_dim_ > 0) batch_.cond = torch::empty({batch_size, cond_dim_});
  }
  int64_t* idx = index_.data_ptr<int64_t>();
  for (int b = 0; b < batch_size; ++b) {
    idx[b] = static_cast<int64_t>(rng.UniformInt(static_cast<uint64_t>(size_)));
  }
  at::index_select_out(batch_.obs, obs_, 0, index_);
  at::index_select_out(batch_.actions, actions_, 0, index_);
  at::index_select_out(batch_.rewards, rewards_, 0, index_);
  at::index_select_out(batch_.next_obs, next_obs_, 0, index_);
  at::index_select_out(batch_.terminated, terminated_, 0, index_);
  if (cond_dim_ > 0) at::index_select_out(batch_.cond, cond_, 0, index_);
  return batch_;
}

absl::Status ReplayBuffer::Save(const std::string& path) const {
  File f(std::fopen(path.c_str(), "wb"));
  if (!f) return absl::UnavailableError(absl::StrCat("cannot create ", path));
  Header h{kMagic, capacity_, size_, next_, obs_dim_, act_dim_, cond_dim_, 0};
  bool ok = std::fwrite(&h, sizeof(h), 1, f.get()) == 1;
  auto write = [&](const torch::Tensor& t, int dim) {
    if (dim == 0 || size_ == 0) return;
    const size_t n = static_cast<size_t>(size_) * dim;
    ok = ok && std::fwrite(t.data_ptr<float>(), sizeof(float), n, f.get()) == n;
  };
  write(obs_, obs_dim_);
  write(actions_, act_dim_);
  write(rewards_, 1);
  write(next_obs_, obs_dim_);
  write(terminated_, 1);
  if (cond_dim_ > 0) write(cond_, cond_dim_);
  ok = ok && std::fflush(f.get()) == 0;
  if (!ok) return absl::UnavailableError(absl::StrCat("cannot write ", path));
  return absl::OkStatus();
}

absl::Status ReplayBuffer::Load(const std::string& path) {
  File f(std::fopen(path.c_str(), "rb"));
  if (!f) return absl::NotFoundError(absl::StrCat("cannot open ", path));
  Header h;
  if (std::fread(&h, sizeof(h), 1, f.get()) != 1 || h.magic != kMagic) {
    return absl::DataLossError(
        absl::StrCat(path, ": not a replay buffer snapshot"));
  }
  if (h.obs_dim != obs_dim_ || h.act_dim != act_dim_ ||
      h.cond_dim != cond_dim_ || h.capacity != capacity_ || h.size < 0 ||
      h.size > capacity_ || h.next < 0 || h.next >= capacity_) {
    return absl::FailedPreconditionError(
        absl::StrCat(path, ": snapshot shape (capacity ", h.capacity, ", dims ",
                     h.obs_dim, "/", h.act_dim, "/", h.cond_dim,
                     ") does not match this buffer (capacity ", capacity_,
                     ", dims ", obs_dim_, "/", act_dim_, "/", cond_dim_, ")"));
  }
  bool ok = true;
  auto read = [&](torch::Tensor& t, int dim) {
    if (dim == 0 || h.size == 0) return;
    const size_t n = static_cast<size_t>(h.size) * dim;
    ok = ok && std::fread(t.data_ptr<float>(), sizeof(float), n, f.get()) == n;
  };
  read(obs_, obs_dim_);
  read(actions_, act_dim_);
  read(rewards_, 1);
  read(next_obs_, obs_dim_);
  read(terminated_, 1);
  if (cond_dim_ > 0) read(cond_, cond_dim_);
  if (!ok)
    return absl::DataLossError(absl::StrCat(path, ": truncated snapshot"));
  size_ = h.size;
  next_ = h.next;
  return absl::OkStatus();
}

}  // namespace vte
