#include "tests/serving/test_bundle.h"

#include <torch/torch.h>

#include <chrono>
#include <filesystem>
#include <thread>
#include <utility>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "vte/util/file_util.h"
#include "vte/util/proto_text.h"

namespace vte::testing {
namespace {

namespace fs = std::filesystem;

constexpr char kWeights[] = "weights.pt";
constexpr char kOptions[] = "test_delay_ms";
constexpr char kActDelay[] = "test_act_delay_ms";

struct TestNetImpl : torch::nn::Module {
  TestNetImpl(int obs, int act, int dim, int levels)
      : encoder(
            register_module("encoder", torch::nn::Linear(obs + act, 2 * dim))),
        classifier(
            register_module("classifier", torch::nn::Linear(dim, levels))),
        regressor(register_module("regressor", torch::nn::Linear(dim, 1))),
        policy(register_module("policy", torch::nn::Linear(obs + dim, act))) {}
  torch::nn::Linear encoder, classifier, regressor, policy;
};
TORCH_MODULE(TestNet);

torch::Tensor Rows(absl::Span<const float> v, int64_t width) {
  // from_blob does not copy; the callers' spans outlive the tensors
  return torch::from_blob(const_cast<float*>(v.data()),
                          {static_cast<int64_t>(v.size()) / width, width},
                          torch::kFloat32);
}

void Out(const torch::Tensor& t, std::vector<float>* out) {
  torch::Tensor c = t.contiguous();
  out->assign(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

class TestBundle final : public Bundle {
 public:
  TestBundle(v1::ModelManifest manifest, TestNet net, int delay_ms,
             int act_delay_ms, bool with_policy)
      : manifest_(std::move(manifest)),
        net_(std::move(net)),
        delay_ms_(delay_ms),
        act_delay_ms_(act_delay_ms),
        with_policy_(with_policy) {
    net_->eval();
  }

  const v1::ModelManifest& manifest() const override { return manifest_; }

  absl::Status Embed(absl::Span<const TrajectoryInput> trajs,
                     std::vector<float>* mu,
                     std::vector<float>* logvar) const override {
    Delay();
    c10::InferenceMode guard;
    const int obs = manifest_.obs_dim(), act = manifest_.act_dim();
    std::vector<torch::Tensor> pooled;
    for (const TrajectoryInput& t : trajs) {
      if (t.steps < 1 || static_cast<int64_t>(t.obs.size()) != t.steps * obs ||
          static_cast<int64_t>(t.act.size()) != t.steps * act) {
        return absl::InvalidArgumentError("test bundle: bad trajectory");
      }
      pooled.push_back(
          torch::cat({Rows(t.obs, obs), Rows(t.act, act)}, 1).mean(0));
    }
    torch::Tensor h = net_->encoder->forward(torch::stack(pooled));
    auto halves = h.chunk(2, 1);
    Out(halves[0], mu);
    Out(halves[1], logvar);
    return absl::OkStatus();
  }

  absl::Status Classify(absl::Span<const float> e,
                        std::vector<float>* probabilities) const override {
    Delay();
    c10::InferenceMode guard;
    Out(torch::softmax(
            net_->classifier->forward(Rows(e, manifest_.embedding_dim())), 1),
        probabilities);
    return absl::OkStatus();
  }

  absl::Status PredictReturn(absl::Span<const float> e,
                             std::vector<float>* returns) const override {
    Delay();
    c10::InferenceMode guard;
    Out(500.0 + 100.0 * net_->regressor->forward(
                            Rows(e, manifest_.embedding_dim())),
        returns);
    return absl::OkStatus();
  }

  absl::Status Act(absl::Span<const float> states, absl::Span<const float> e,
                   bool deterministic, uint64_t seed,
                   std::vector<float>* actions) const override {
    if (!with_policy_)
      return absl::FailedPreconditionError("test bundle: no policy");
    Delay();
    if (act_delay_ms_ > 0)
      std::this_thread::sleep_for(std::chrono::milliseconds(act_delay_ms_));
    c10::InferenceMode guard;
    torch::Tensor x = torch::cat(
        {Rows(states, manifest_.obs_dim()), Rows(e, manifest_.embedding_dim())},
        1);
    torch::Tensor pre = net_->policy->forward(x);
    if (!deterministic) {
      auto gen = at::make_generator<at::CPUGeneratorImpl>(seed);
      pre = pre + 0.5 * torch::randn(pre.sizes(), gen);
    }
    Out(torch::tanh(pre), actions);
    return absl::OkStatus();
  }

  absl::Status WarmUp() const override { return absl::OkStatus(); }

 private:
  void Delay() const {
    if (delay_ms_ > 0)
      std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms_));
  }

  v1::ModelManifest manifest_;
  mutable TestNet
      net_;  // forward() is not const, but eval-mode forwards are thread-safe
  int delay_ms_;
  int act_delay_ms_;
  bool with_policy_;
};

}  // namespace

TestBundleSpec SpecFor(const std::string& name, int64_t version) {
  TestBundleSpec s;
  s.name = name;
  s.version = version;
  if (name == "walker2d") {
    s.env_id = "Walker2d-v4";
    s.obs_dim = 17;
    s.act_dim = 6;
  } else if (name == "halfcheetah") {
    s.env_id = "HalfCheetah-v4";
    s.obs_dim = 17;
    s.act_dim = 6;
  }
  s.seed = std::hash<std::string>()(name) + version;
  return s;
}

absl::Status WriteTestBundle(const std::string& dir,
                             const TestBundleSpec& spec) {
  if (auto s = MakeDirectories(dir); !s.ok()) return s;
  TestNet net(spec.obs_dim, spec.act_dim, spec.embedding_dim,
              static_cast<int>(spec.level_names.size()));
  {
    torch::NoGradGuard no_grad;
    auto gen = at::make_generator<at::CPUGeneratorImpl>(spec.seed);
    for (torch::Tensor& p : net->parameters())
      p.copy_(0.5 * torch::randn(p.sizes(), gen));
  }
  const std::string weights = (fs::path(dir) / kWeights).string();
  try {
    torch::save(net, weights);
  } catch (const c10::Error& e) {
    return absl::InternalError(
        absl::StrCat(weights, ": ", e.what_without_backtrace()));
  }
  auto bytes = ReadFile(weights);
  if (!bytes.ok()) return bytes.status();

  v1::ModelManifest m;
  m.set_name(spec.name);
  m.set_version(spec.version);
  m.set_env_id(spec.env_id);
  m.set_obs_dim(spec.obs_dim);
  m.set_act_dim(spec.act_dim);
  m.set_embedding_dim(spec.embedding_dim);
  for (const std::string& l : spec.level_names) m.add_level_names(l);
  m.set_encoder(spec.encoder);
  m.set_act_policy(spec.with_policy
                       ? v1::ModelManifest::VTE_DECODER
                       : v1::ModelManifest::ACT_POLICY_UNSPECIFIED);
  v1::FileRef& f = (*m.mutable_files())["test"];
  f.set_path(kWeights);
  f.set_fnv1a64(Fnv1a64(*bytes));
  f.set_size(static_cast<int64_t>(bytes->size()));
  m.mutable_provenance()->set_command_line("tests/serving/test_bundle.cc");
  for (const auto& [file, ms] :
       {std::make_pair(kOptions, spec.delay_ms),
        std::make_pair(kActDelay, spec.act_delay_ms)}) {
    if (ms <= 0) continue;
    if (auto s = WriteFileAtomically((fs::path(dir) / file).string(),
                                     absl::StrCat(ms));
        !s.ok()) {
      return s;
    }
  }
  return WriteTextProto((fs::path(dir) / "manifest.pbtxt").string(), m);
}

absl::Status PublishTestBundle(const std::string& base,
                               const TestBundleSpec& spec) {
  const fs::path final_dir = fs::path(base) / absl::StrCat(spec.version);
  const fs::path tmp = fs::path(base) / absl::StrCat(spec.version, ".tmp");
  std::error_code ec;
  fs::remove_all(tmp, ec);
  if (auto s = WriteTestBundle(tmp.string(), spec); !s.ok()) return s;
  fs::rename(tmp, final_dir, ec);
  if (ec)
    return absl::InternalError(
        absl::StrCat(final_dir.string(), ": ", ec.message()));
  return absl::OkStatus();
}

absl::StatusOr<std::unique_ptr<Bundle>> LoadTestBundle(const std::string& dir) {
  const std::string manifest_path = (fs::path(dir) / "manifest.pbtxt").string();
  auto m = ReadTextProto<v1::ModelManifest>(manifest_path);
  if (!m.ok()) return m.status();
  auto file = m->files().find("test");
  if (file == m->files().end()) {
    return absl::InvalidArgumentError(
        absl::StrCat(manifest_path, ": files: no \"test\""));
  }
  const std::string weights = (fs::path(dir) / file->second.path()).string();
  auto bytes = ReadFile(weights);
  if (!bytes.ok()) return bytes.status();
  if (Fnv1a64(*bytes) != file->second.fnv1a64() ||
      static_cast<int64_t>(bytes->size()) != file->second.size()) {
    return absl::DataLossError(absl::StrCat(weights, ": digest does not match ",
                                            manifest_path, " files[\"test\"]"));
  }
  if (m->obs_dim() < 1 || m->act_dim() < 1 || m->embedding_dim() < 1 ||
      m->level_names().empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(manifest_path, ": bad dims"));
  }
  TestNet net(m->obs_dim(), m->act_dim(), m->embedding_dim(),
              m->level_names_size());
  try {
    torch::load(net, weights);
  } catch (const c10::Error& e) {
    return absl::InvalidArgumentError(
        absl::StrCat(weights, ": ", e.what_without_backtrace()));
  }
  auto read_ms = [&](const char* file) {
    int ms = 0;
    if (auto d = ReadFile((fs::path(dir) / file).string()); d.ok()) {
      if (!absl::SimpleAtoi(absl::StripAsciiWhitespace(*d), &ms)) ms = 0;
    }
    return ms;
  };
  const bool with_policy =
      m->act_policy() != v1::ModelManifest::ACT_POLICY_UNSPECIFIED;
  return std::unique_ptr<Bundle>(std::make_unique<TestBundle>(
      *std::move(m), std::move(net), read_ms(kOptions), read_ms(kActDelay),
      with_policy));
}

}  // namespace vte::testing
