// Seeded fuzzing of vte-server's protobuf request path: thousands of
// malformed requests (fields omitted, wrong dims, NaN and infinity, step
// counts far from the data, zero and negative counts, unknown models and
// versions, invalid UTF-8, corrupted or random payload bytes through a
// generic stub), interleaved with valid ones, from several client threads
// at once against the real vte-server on a tiny untrained bundle, with
// dynamic batching on and one worker, so that broken calls share batches
// with good ones.
//
// Every answer must be OK (valid requests, and random payloads that happen
// to be valid) or one of the codes the API promises for bad input; never
// INTERNAL, UNKNOWN, UNIMPLEMENTED or a dropped connection. Afterwards the
// process must still be running and answer valid Act and Embed calls
// exactly as in-process inference does.
#include <grpcpp/generic/generic_stub.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <future>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "tests/serving/end_to_end_fixture.h"
#include "tests/test_util/server_process.h"
#include "tests/test_util/status_matchers.h"
#include "vte/bundle/torch_bundle.h"
#include "vte/client/vte_client.h"
#include "vte/serving/metrics.h"
#include "vte/serving/servable.h"
#include "vte/util/file_util.h"
#include "vte/util/random.h"

namespace vte::testing {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

// The served bundle (vte-trainer untrained-bundle --env hopper) and the
// limits the server is started with; small, so that over-limit requests stay
// cheap.
constexpr int kObsDim = 11, kActDim = 3, kEmbeddingDim = 4;
constexpr int kMaxSteps = 40, kMaxTrajectories = 6, kMaxTotalSteps = 100;
constexpr int kMaxStates = 16;
constexpr int kMaxMessageBytes = 64 << 10;
constexpr char kModel[] = "hopper";

constexpr int kThreads = 4;
constexpr int kCasesPerThread = 800;

// One request: the method, the payload bytes, what was done to it, and
// whether it is certainly invalid (it must then fail) or certainly valid
// (it must then succeed).
struct FuzzCase {
  std::string method;  // e.g. "Act"
  std::string payload;
  std::string what;
  enum Expect { kMustFail, kMustSucceed, kAnyAllowed } expect = kMustFail;
};

class RequestFuzzer {
 public:
  explicit RequestFuzzer(uint64_t seed) : rng_(seed) {}

  FuzzCase Next() {
    const uint64_t pick = rng_.UniformInt(100);
    FuzzCase c;
    if (pick < 10) {
      c = Valid();
    } else if (pick < 30) {
      c = BrokenEmbed();
    } else if (pick < 42) {
      c = BrokenHead("Classify");
    } else if (pick < 54) {
      c = BrokenHead("PredictReturn");
    } else if (pick < 76) {
      c = BrokenAct();
    } else if (pick < 81) {
      c = BrokenMetadata();
    } else if (pick < 90) {
      c = CorruptedPayload();
    } else if (pick < 99) {
      c = RandomPayload();
    } else {
      c = OversizedPayload();
    }
    return c;
  }

 private:
  int Int(int lo, int hi) {  // uniform in [lo, hi]
    return lo + static_cast<int>(rng_.UniformInt(hi - lo + 1));
  }
  bool Coin() { return rng_.UniformInt(2) == 0; }
  float Value() { return static_cast<float>(rng_.Uniform(-3.0, 3.0)); }
  float NonFinite() {
    switch (rng_.UniformInt(3)) {
      case 0:
        return std::numeric_limits<float>::quiet_NaN();
      case 1:
        return std::numeric_limits<float>::infinity();
      default:
        return -std::numeric_limits<float>::infinity();
    }
  }
  std::string RandomBytes(int n) {
    std::string s(n, '\0');
    for (char& ch : s) ch = static_cast<char>(rng_.UniformInt(256));
    return s;
  }

  // Names that need not be UTF-8 go in as a placeholder of the same length,
  // swapped for the raw bytes after serialising (protobuf refuses, and
  // logs, non-UTF-8 strings when serialising; the server must cope anyway).
  static constexpr int kRawNameBytes = 12;
  static constexpr char kPlaceholder[] = "@@raw-name@@";
  static_assert(sizeof(kPlaceholder) == kRawNameBytes + 1);
  void SetRawName(v1::ModelSpec* spec, std::string bytes) {
    spec->set_name(kPlaceholder);
    raw_name_ = std::move(bytes);
  }
  std::string Serialize(const google::protobuf::Message& m) {
    std::string out = m.SerializeAsString();
    if (!raw_name_.empty()) {
      const size_t at = out.find(kPlaceholder);
      if (at != std::string::npos) out.replace(at, kRawNameBytes, raw_name_);
      raw_name_.clear();
    }
    return out;
  }

  v1::ModelSpec GoodSpec() {
    v1::ModelSpec s;
    s.set_name(kModel);
    if (Coin()) s.set_version(1);
    return s;
  }
  v1::Trajectory GoodTrajectory(int steps) {
    v1::Trajectory t;
    t.set_steps(steps);
    for (int i = 0; i < steps * kObsDim; ++i) t.add_observations(Value());
    for (int i = 0; i < steps * kActDim; ++i) t.add_actions(Value());
    return t;
  }
  void GoodTrajectories(
      google::protobuf::RepeatedPtrField<v1::Trajectory>* out) {
    const int n = Int(1, 3);
    for (int i = 0; i < n; ++i) *out->Add() = GoodTrajectory(Int(1, 20));
  }
  void GoodEmbeddings(v1::EmbeddingList* e) {
    e->set_count(Int(1, 4));
    for (int i = 0; i < e->count() * kEmbeddingDim; ++i) e->add_values(Value());
  }
  v1::ActRequest GoodAct() {
    v1::ActRequest r;
    *r.mutable_model_spec() = GoodSpec();
    r.set_num_states(Int(1, 5));
    for (int i = 0; i < r.num_states() * kObsDim; ++i) r.add_states(Value());
    const int embeddings = Coin() ? 1 : r.num_states();
    for (int i = 0; i < embeddings * kEmbeddingDim; ++i)
      r.add_embeddings(Value());
    if (Coin()) {
      r.set_sample(true);
      r.set_seed(rng_.NextU64());
    }
    return r;
  }

  // A spec that cannot be served: omitted, no or an unknown name (some not
  // UTF-8), a negative or an unloaded version.
  std::string BreakSpec(v1::ModelSpec* spec, bool* present) {
    *present = true;
    switch (rng_.UniformInt(7)) {
      case 0:
        *present = false;
        return "model_spec omitted";
      case 1:
        spec->clear_name();
        return "model_spec.name empty";
      case 2:
        spec->set_name(absl::StrCat("no_such_model_", rng_.UniformInt(1000)));
        return "unknown model";
      case 3:
        SetRawName(spec, RandomBytes(kRawNameBytes));
        return "random bytes as model name";
      case 4:
        spec->set_version(-1 - static_cast<int64_t>(rng_.UniformInt(1000)));
        return "negative version";
      case 5:
        spec->set_version(
            Coin() ? std::numeric_limits<int64_t>::max()
                   : 2 + static_cast<int64_t>(rng_.UniformInt(1000000)));
        return "unloaded version";
      default:
        SetRawName(spec, std::string("hopper\xff\xfe"
                                     "1234"));
        return "name not UTF-8";
    }
  }

  // Breaks one trajectory of a non-empty list (or the list itself).
  std::string BreakTrajectories(
      google::protobuf::RepeatedPtrField<v1::Trajectory>* ts) {
    v1::Trajectory& t = (*ts)[Int(0, ts->size() - 1)];
    switch (rng_.UniformInt(11)) {
      case 0:
        ts->Clear();
        return "no trajectories";
      case 1:
        t.set_steps(0);
        return "steps 0";
      case 2:
        t.set_steps(-static_cast<int64_t>(rng_.UniformInt(1000000)) - 1);
        return "negative steps";
      case 3:
        t.set_steps(Coin() ? std::numeric_limits<int64_t>::max()
                           : kMaxSteps + 1 + Int(0, 1000000));
        return "huge steps, little data";
      case 4:
        t.set_steps(t.steps() + Int(1, 5));
        return "steps above the data";
      case 5:
        if (t.steps() > 1) {
          t.set_steps(t.steps() - 1);
          return "steps below the data";
        }
        t.clear_observations();
        return "observations omitted";
      case 6:
        if (Coin()) {
          t.clear_observations();
          return "observations omitted";
        }
        for (int i = 0; i < Int(1, kObsDim - 1); ++i)
          t.mutable_observations()->RemoveLast();
        return "observations short";
      case 7:
        if (Coin()) {
          t.clear_actions();
          return "actions omitted";
        }
        for (int i = 0; i < Int(1, 7); ++i) t.add_actions(Value());
        return "actions long";
      case 8: {
        const bool obs = Coin();
        auto* values = obs ? t.mutable_observations() : t.mutable_actions();
        values->Set(Int(0, values->size() - 1), NonFinite());
        return obs ? "non-finite observation" : "non-finite action";
      }
      case 9: {
        ts->Clear();
        const int n = kMaxTrajectories + Int(1, 3);
        for (int i = 0; i < n; ++i) *ts->Add() = GoodTrajectory(1);
        return "too many trajectories";
      }
      default: {
        ts->Clear();
        for (int i = 0; i < 3; ++i) *ts->Add() = GoodTrajectory(kMaxSteps);
        return "too many steps in one call";
      }
    }
  }

  std::string BreakEmbeddings(v1::EmbeddingList* e) {
    switch (rng_.UniformInt(6)) {
      case 0:
        e->set_count(0);
        e->clear_values();
        return "embeddings.count 0";
      case 1:
        e->set_count(-1 - Int(0, 1000000));
        return "negative embeddings.count";
      case 2:
        e->set_count(Coin() ? std::numeric_limits<int32_t>::max()
                            : kMaxStates + Int(1, 1000));
        return "huge embeddings.count, little data";
      case 3:
        e->add_values(Value());
        return "an extra embedding value";
      case 4:
        e->mutable_values()->RemoveLast();
        return "a missing embedding value";
      default:
        e->set_values(Int(0, e->values_size() - 1), NonFinite());
        return "non-finite embedding";
    }
  }

  FuzzCase Valid() {
    FuzzCase c;
    c.expect = FuzzCase::kMustSucceed;
    switch (rng_.UniformInt(4)) {
      case 0: {
        v1::EmbedRequest r;
        *r.mutable_model_spec() = GoodSpec();
        GoodTrajectories(r.mutable_trajectories());
        c.method = "Embed";
        c.payload = Serialize(r);
        break;
      }
      case 1: {
        v1::ClassifyRequest r;
        *r.mutable_model_spec() = GoodSpec();
        if (Coin()) {
          GoodTrajectories(r.mutable_trajectories()->mutable_trajectories());
        } else {
          GoodEmbeddings(r.mutable_embeddings());
        }
        c.method = "Classify";
        c.payload = Serialize(r);
        break;
      }
      case 2: {
        v1::PredictReturnRequest r;
        *r.mutable_model_spec() = GoodSpec();
        GoodEmbeddings(r.mutable_embeddings());
        c.method = "PredictReturn";
        c.payload = Serialize(r);
        break;
      }
      default:
        c.method = "Act";
        c.payload = Serialize(GoodAct());
    }
    c.what = "valid";
    return c;
  }

  FuzzCase BrokenEmbed() {
    v1::EmbedRequest r;
    *r.mutable_model_spec() = GoodSpec();
    GoodTrajectories(r.mutable_trajectories());
    FuzzCase c;
    c.method = "Embed";
    if (Coin()) {
      bool present;
      c.what = BreakSpec(r.mutable_model_spec(), &present);
      if (!present) r.clear_model_spec();
    } else {
      c.what = BreakTrajectories(r.mutable_trajectories());
    }
    c.payload = Serialize(r);
    return c;
  }

  template <typename Request>
  FuzzCase BrokenHeadOf(const std::string& method) {
    Request r;
    *r.mutable_model_spec() = GoodSpec();
    const bool from_trajectories = Coin();
    if (from_trajectories) {
      GoodTrajectories(r.mutable_trajectories()->mutable_trajectories());
    } else {
      GoodEmbeddings(r.mutable_embeddings());
    }
    FuzzCase c;
    c.method = method;
    switch (rng_.UniformInt(3)) {
      case 0: {
        bool present;
        c.what = BreakSpec(r.mutable_model_spec(), &present);
        if (!present) r.clear_model_spec();
        break;
      }
      case 1:
        r.clear_input();
        c.what = "neither trajectories nor embeddings";
        break;
      default:
        c.what = from_trajectories
                     ? BreakTrajectories(
                           r.mutable_trajectories()->mutable_trajectories())
                     : BreakEmbeddings(r.mutable_embeddings());
    }
    c.payload = Serialize(r);
    return c;
  }
  FuzzCase BrokenHead(const std::string& method) {
    return method == "Classify"
               ? BrokenHeadOf<v1::ClassifyRequest>(method)
               : BrokenHeadOf<v1::PredictReturnRequest>(method);
  }

  FuzzCase BrokenAct() {
    v1::ActRequest r = GoodAct();
    FuzzCase c;
    c.method = "Act";
    const int n = r.num_states();
    switch (rng_.UniformInt(10)) {
      case 0: {
        bool present;
        c.what = BreakSpec(r.mutable_model_spec(), &present);
        if (!present) r.clear_model_spec();
        break;
      }
      case 1:
        r.set_num_states(0);
        c.what = "num_states 0";
        break;
      case 2:
        r.set_num_states(-1 - Int(0, 1000000));
        c.what = "negative num_states";
        break;
      case 3:
        r.set_num_states(Coin() ? std::numeric_limits<int32_t>::max()
                                : kMaxStates + Int(1, 1000));
        c.what = "huge num_states, few states";
        break;
      case 4:
        r.set_num_states(n + Int(1, 3));
        c.what = "num_states above the states";
        break;
      case 5:
        if (Coin()) {
          r.clear_states();
          c.what = "states omitted";
        } else {
          r.add_states(Value());
          c.what = "a state value too many";
        }
        break;
      case 6:
        // neither one embedding nor one per state
        r.clear_embeddings();
        if (Coin()) {
          c.what = "embeddings omitted";
        } else {
          for (int i = 0; i < kEmbeddingDim + Int(1, kEmbeddingDim - 1); ++i)
            r.add_embeddings(Value());
          c.what = "embeddings of no whole count";
        }
        break;
      case 7:
        r.set_states(Int(0, r.states_size() - 1), NonFinite());
        c.what = "non-finite state";
        break;
      case 8:
        r.set_embeddings(Int(0, r.embeddings_size() - 1), NonFinite());
        c.what = "non-finite embedding";
        break;
      default: {
        // too many states for the server, the data complete
        const int m = kMaxStates + Int(1, 8);
        r.set_num_states(m);
        r.clear_states();
        for (int i = 0; i < m * kObsDim; ++i) r.add_states(Value());
        c.what = "more states than max_states_per_call";
      }
    }
    c.payload = Serialize(r);
    return c;
  }

  FuzzCase BrokenMetadata() {
    v1::GetModelMetadataRequest r;
    *r.mutable_model_spec() = GoodSpec();
    bool present;
    FuzzCase c;
    c.method = "GetModelMetadata";
    c.what = BreakSpec(r.mutable_model_spec(), &present);
    if (!present) r.clear_model_spec();
    c.payload = Serialize(r);
    return c;
  }

  // A valid request's bytes truncated, or with bytes overwritten: often not
  // parseable, sometimes another (valid or invalid) request.
  FuzzCase CorruptedPayload() {
    FuzzCase c = Valid();
    c.expect = FuzzCase::kAnyAllowed;
    if (c.payload.empty()) return c;
    if (Coin()) {
      c.payload.resize(rng_.UniformInt(c.payload.size()));
      c.what = "truncated payload";
    } else {
      const int flips = Int(1, 8);
      for (int i = 0; i < flips; ++i)
        c.payload[rng_.UniformInt(c.payload.size())] =
            static_cast<char>(rng_.UniformInt(256));
      c.what = "overwritten payload bytes";
    }
    return c;
  }

  FuzzCase RandomPayload() {
    static const char* const kMethods[] = {
        "Embed", "Classify",         "PredictReturn",
        "Act",   "GetModelMetadata", "ListModels"};
    FuzzCase c;
    c.expect = FuzzCase::kAnyAllowed;
    c.method = kMethods[rng_.UniformInt(6)];
    c.payload = RandomBytes(Int(0, 400));
    c.what = "random payload bytes";
    return c;
  }

  // A valid-looking Embed over the server's max_message_bytes.
  FuzzCase OversizedPayload() {
    v1::EmbedRequest r;
    *r.mutable_model_spec() = GoodSpec();
    v1::Trajectory* t = r.add_trajectories();
    t->set_steps(1);
    t->mutable_observations()->Resize(kMaxMessageBytes / 4 + 16, 0.5f);
    FuzzCase c;
    c.method = "Embed";
    c.payload = Serialize(r);
    c.what = "message over max_message_bytes";
    return c;
  }

  Rng rng_;
  std::string raw_name_;  // pending for Serialize
};

// Codes the API allows for bad input (vte_service.proto).
bool IsBadInputCode(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::NOT_FOUND:
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
    case grpc::StatusCode::FAILED_PRECONDITION:
    case grpc::StatusCode::OUT_OF_RANGE:
      return true;
    default:
      return false;
  }
}

std::string CodeName(const grpc::Status& s) {
  return std::string(
      serving::StatusCodeName(static_cast<absl::StatusCode>(s.error_code())));
}

grpc::ByteBuffer ToBuffer(const std::string& bytes) {
  grpc::Slice slice(bytes);
  return grpc::ByteBuffer(&slice, 1);
}

std::string FromBuffer(const grpc::ByteBuffer& buffer) {
  std::vector<grpc::Slice> slices;
  std::string out;
  if (!buffer.Dump(&slices).ok()) return out;
  for (const grpc::Slice& s : slices)
    out.append(reinterpret_cast<const char*>(s.begin()), s.size());
  return out;
}

// Sends `payload` as the request of /vte.v1.VteService/<method>.
grpc::Status CallRaw(grpc::GenericStub& stub, const std::string& method,
                     const std::string& payload, std::string* response) {
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(30)));
  grpc::ByteBuffer request = ToBuffer(payload), reply;
  std::promise<grpc::Status> done;
  stub.UnaryCall(&context, absl::StrCat("/vte.v1.VteService/", method),
                 grpc::StubOptions(), &request, &reply,
                 [&done](grpc::Status s) { done.set_value(std::move(s)); });
  grpc::Status status = done.get_future().get();
  if (status.ok()) *response = FromBuffer(reply);
  return status;
}

// An OK answer must have the shape its request asks for.
std::string CheckAnswer(const FuzzCase& c, const std::string& bytes) {
  if (c.method == "Act") {
    v1::ActRequest q;
    v1::ActResponse a;
    if (!q.ParseFromString(c.payload) || !a.ParseFromString(bytes))
      return "unparseable";
    if (a.actions_size() != q.num_states() * kActDim)
      return absl::StrCat(a.actions_size(), " actions for ", q.num_states(),
                          " states");
    for (float x : a.actions())
      if (!(std::abs(x) <= 1.0f)) return "an action outside [-1, 1]";
  } else if (c.method == "Embed") {
    v1::EmbedRequest q;
    v1::EmbedResponse a;
    if (!q.ParseFromString(c.payload) || !a.ParseFromString(bytes))
      return "unparseable";
    if (a.embeddings_size() != q.trajectories_size())
      return "one embedding per trajectory expected";
    for (const v1::Embedding& e : a.embeddings())
      if (e.mean_size() != kEmbeddingDim) return "embedding of the wrong size";
  } else if (c.method == "Classify") {
    v1::ClassifyResponse a;
    if (!a.ParseFromString(bytes) || a.classifications_size() < 1)
      return "no classification";
  } else if (c.method == "PredictReturn") {
    v1::PredictReturnResponse a;
    if (!a.ParseFromString(bytes) || a.returns_size() < 1) return "no return";
  }
  return "";
}

class RequestFuzzTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = FreshTestDir();
    CommandResult made = RunCommand(
        {VTE_TRAINER_BINARY, "untrained-bundle", "--env", "hopper", "--out",
         dir_ + "/models", "--version", "1", "--seed", "3"});
    ASSERT_EQ(made.exit_code, 0) << made.err;
    ASSERT_THAT(WriteFileAtomically(dir_ + "/models/models.pbtxt",
                                    "models { name: \"hopper\" }\n"),
                IsOk());
    auto server = ServerProcess::StartProgram(
        VTE_SERVER_BINARY, dir_,
        absl::StrCat("model_repository: \"", dir_,
                     "/models\"\n"
                     "poll_interval_seconds: 0\n"
                     "worker_threads: 1\n"
                     "batching { enabled: true max_batch_size: 8 }\n"
                     "error_logs_per_second: 1000\n"
                     "limits { max_steps_per_trajectory: ",
                     kMaxSteps,
                     " max_trajectories_per_call: ", kMaxTrajectories,
                     " max_total_steps_per_call: ", kMaxTotalSteps,
                     " max_states_per_call: ", kMaxStates,
                     " max_message_bytes: ", kMaxMessageBytes, " }\n"));
    ASSERT_THAT(server, IsOk());
    server_ = *std::move(server);
  }

  bool ServerRunning() const {
    int status = 0;
    return server_->pid() > 0 && waitpid(server_->pid(), &status, WNOHANG) == 0;
  }

  std::string dir_;
  std::unique_ptr<ServerProcess> server_;
};

TEST_F(RequestFuzzTest, MalformedRequestsGetBadInputCodesAndLeaveTheServerUp) {
  auto channel = client::MakeChannel(server_->address());
  grpc::GenericStub stub(channel);

  struct Failure {
    int thread, index;
    FuzzCase c;
    std::string problem;
  };
  std::mutex results_mu;
  std::vector<Failure> failures;
  std::map<std::string, int> codes;  // code name -> answers
  std::set<std::string> kinds;       // the mutations that ran
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      RequestFuzzer fuzzer(1000 + t);
      for (int i = 0; i < kCasesPerThread; ++i) {
        FuzzCase c = fuzzer.Next();
        std::string response;
        grpc::Status s = CallRaw(stub, c.method, c.payload, &response);
        std::string problem;
        if (s.ok()) {
          if (c.expect == FuzzCase::kMustFail) problem = "answered OK";
          if (problem.empty()) problem = CheckAnswer(c, response);
        } else if (!IsBadInputCode(s.error_code())) {
          problem = absl::StrCat(CodeName(s), ": ", s.error_message());
        } else if (c.expect == FuzzCase::kMustSucceed) {
          problem = absl::StrCat("valid request failed: ", s.error_message());
        } else if (s.error_message().empty()) {
          problem = "an error without a message";
        }
        std::lock_guard<std::mutex> lock(results_mu);
        ++codes[CodeName(s)];
        kinds.insert(absl::StrCat(c.method, ": ", c.what));
        if (!problem.empty()) failures.push_back({t, i, c, problem});
      }
    });
  }
  for (std::thread& t : threads) t.join();

  for (size_t i = 0; i < failures.size() && i < 20; ++i) {
    const Failure& f = failures[i];
    ADD_FAILURE() << "thread " << f.thread << " case " << f.index << " ("
                  << f.c.method << ", " << f.c.what << ", "
                  << f.c.payload.size() << " bytes): " << f.problem;
  }
  EXPECT_TRUE(failures.empty())
      << failures.size() << " of " << kThreads * kCasesPerThread << " cases";
  std::string summary;
  for (const auto& [code, n] : codes)
    absl::StrAppend(&summary, code, "=", n, " ");
  std::cout << "answers by code: " << summary << "; " << kinds.size()
            << " kinds of case\n";
  // the fuzzer reached the failure classes it is meant to
  EXPECT_GT(codes["INVALID_ARGUMENT"], 1000);
  EXPECT_GT(codes["NOT_FOUND"], 50);
  EXPECT_GT(codes["RESOURCE_EXHAUSTED"], 100);
  EXPECT_GT(codes["OK"], 100);
  EXPECT_GT(kinds.size(), 80u);

  // a payload that is no protobuf at all names the request type; an empty
  // one is a valid (empty) message
  std::string ignored;
  EXPECT_THAT(
      CallRaw(stub, "Act", std::string("\xff\xff\xff", 3), &ignored),
      StatusIs(absl::StatusCode::kInvalidArgument,
               "request: the payload is not a valid vte.v1.ActRequest"));
  EXPECT_THAT(CallRaw(stub, "ListModels", "", &ignored), IsOk());
  EXPECT_THAT(CallRaw(stub, "Embed", "", &ignored),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       "model_spec.name: required"));

  // still the same process, answering exactly as in-process inference
  ASSERT_TRUE(ServerRunning()) << server_->Log();
  auto local = LoadBundle(dir_ + "/models/hopper/1");
  ASSERT_THAT(local, IsOk());
  client::VteClient client(channel, absl::Seconds(30));
  v1::EmbedRequest embed;
  embed.mutable_model_spec()->set_name(kModel);
  *embed.add_trajectories() = MakeTrajectory(25, kObsDim, kActDim, 5);
  auto embedded = client.Embed(embed);
  ASSERT_THAT(embedded, IsOk());
  std::vector<TrajectoryInput> views = {View(embed.trajectories(0))};
  std::vector<float> mu, logvar;
  ASSERT_THAT((*local)->Embed(views, &mu, &logvar), IsOk());
  ASSERT_EQ(embedded->embeddings_size(), 1);
  EXPECT_THAT(embedded->embeddings(0).mean(), FloatsNear(mu));

  v1::ActRequest act;
  act.mutable_model_spec()->set_name(kModel);
  act.set_num_states(2);
  for (int i = 0; i < 2 * kObsDim; ++i) act.add_states(0.1f * (i % 7) - 0.3f);
  for (float x : mu) act.add_embeddings(x);
  auto acted = client.Act(act);
  ASSERT_THAT(acted, IsOk());
  // (one embedding for both states: the server repeats it)
  std::vector<float> per_state(mu);
  per_state.insert(per_state.end(), mu.begin(), mu.end());
  std::vector<float> actions;
  ASSERT_THAT(
      (*local)->Act(absl::MakeConstSpan(act.states().data(), act.states_size()),
                    per_state, true, 0, &actions),
      IsOk());
  EXPECT_THAT(acted->actions(), FloatsNear(actions));

  EXPECT_THAT(server_->Log(), HasSubstr("event=request_failed"));
  EXPECT_THAT(server_->Log(), Not(HasSubstr("code=INTERNAL")));
  EXPECT_THAT(server_->Log(), Not(HasSubstr("code=UNKNOWN")));
}

}  // namespace
}  // namespace vte::testing
