// vte-server as a process on a loopback port, called by real clients: every
// RPC against in-process inference, health, reflection, the metrics
// endpoint, the StreamEmbed admission limits, every malformed request, and
// a Python client.
#include <grpcpp/generic/generic_stub.h>

#include <cstdlib>
#include <filesystem>
#include <limits>

#include "absl/strings/match.h"
#include "google/protobuf/descriptor.pb.h"
#include "google/protobuf/unknown_field_set.h"
#include "tests/serving/end_to_end_fixture.h"
#include "vte/client/embed_stream.h"

namespace vte::testing {
namespace {

using ::testing::HasSubstr;
using Code = absl::StatusCode;

class ServerEndToEndTest : public EndToEndTest {};

TEST_F(ServerEndToEndTest, EveryRpcAnswersWhatInProcessInferenceAnswers) {
  WriteRepository({SpecFor("hopper", 3)});
  StartServer();
  std::unique_ptr<Bundle> local = InProcess("hopper", 3);
  ASSERT_NE(local, nullptr);

  // Embed: two trajectories of different lengths
  v1::EmbedRequest embed;
  embed.mutable_model_spec()->set_name("hopper");
  *embed.add_trajectories() = MakeTrajectory(7, 11, 3, 1);
  *embed.add_trajectories() = MakeTrajectory(30, 11, 3, 2);
  auto embedded = client_->Embed(embed);
  ASSERT_THAT(embedded, IsOk());
  EXPECT_EQ(embedded->model_spec().name(), "hopper");
  EXPECT_EQ(embedded->model_spec().version(), 3);
  EXPECT_EQ(embedded->embedding_dim(), 4);
  std::vector<TrajectoryInput> views = {View(embed.trajectories(0)),
                                        View(embed.trajectories(1))};
  std::vector<float> mu, logvar;
  ASSERT_THAT(local->Embed(views, &mu, &logvar), IsOk());
  ASSERT_EQ(embedded->embeddings_size(), 2);
  EXPECT_THAT(embedded->embeddings(0).mean(),
              FloatsNear(std::vector<float>(mu.begin(), mu.begin() + 4)));
  EXPECT_THAT(embedded->embeddings(1).log_variance(),
              FloatsNear(std::vector<float>(logvar.begin() + 4, logvar.end())));

  // Classify and PredictReturn, from trajectories and from embeddings
  std::vector<float> probs, returns;
  ASSERT_THAT(local->Classify(mu, &probs), IsOk());
  ASSERT_THAT(local->PredictReturn(mu, &returns), IsOk());
  v1::ClassifyRequest classify;
  classify.mutable_model_spec()->set_name("hopper");
  *classify.mutable_trajectories()->mutable_trajectories() =
      embed.trajectories();
  auto by_traj = client_->Classify(classify);
  classify.mutable_embeddings()->set_count(2);
  for (float x : mu) classify.mutable_embeddings()->add_values(x);
  auto by_emb = client_->Classify(classify);
  for (const auto* answer : {&by_traj, &by_emb}) {
    ASSERT_THAT(*answer, IsOk());
    ASSERT_EQ((*answer)->classifications_size(), 2);
    EXPECT_THAT((*answer)->level_names(),
                ::testing::ElementsAre("low", "medium", "expert"));
    for (int i = 0; i < 2; ++i) {
      const v1::Classification& c = (*answer)->classifications(i);
      std::vector<float> p(probs.begin() + 3 * i, probs.begin() + 3 * i + 3);
      EXPECT_THAT(c.probabilities(), FloatsNear(p));
      const int best =
          static_cast<int>(std::max_element(p.begin(), p.end()) - p.begin());
      EXPECT_EQ(c.level(), best);
      EXPECT_EQ(c.level_name(), (*answer)->level_names(best));
    }
  }
  v1::PredictReturnRequest predict;
  predict.mutable_model_spec()->set_name("hopper");
  *predict.mutable_trajectories()->mutable_trajectories() =
      embed.trajectories();
  auto ret_traj = client_->PredictReturn(predict);
  ASSERT_THAT(ret_traj, IsOk());
  EXPECT_THAT(ret_traj->returns(), FloatsNear(returns));
  *predict.mutable_embeddings() = classify.embeddings();
  auto ret_emb = client_->PredictReturn(predict);
  ASSERT_THAT(ret_emb, IsOk());
  EXPECT_THAT(ret_emb->returns(), FloatsNear(returns));

  // Act: per-state embeddings, one broadcast embedding, sampled with seeds
  v1::ActRequest act;
  act.mutable_model_spec()->set_name("hopper");
  act.set_num_states(2);
  for (int i = 0; i < 22; ++i) act.add_states(0.05f * i - 0.3f);
  for (float x : mu) act.add_embeddings(x);
  std::vector<float> states(act.states().begin(), act.states().end()), actions;
  ASSERT_THAT(local->Act(states, mu, true, 0, &actions), IsOk());
  auto acted = client_->Act(act);
  ASSERT_THAT(acted, IsOk());
  EXPECT_EQ(acted->act_dim(), 3);
  EXPECT_THAT(acted->actions(), FloatsNear(actions));

  act.clear_embeddings();
  for (int i = 0; i < 4; ++i) act.add_embeddings(mu[i]);
  std::vector<float> both(mu.begin(), mu.begin() + 4);
  both.insert(both.end(), mu.begin(), mu.begin() + 4);
  ASSERT_THAT(local->Act(states, both, true, 0, &actions), IsOk());
  acted = client_->Act(act);
  ASSERT_THAT(acted, IsOk());
  EXPECT_THAT(acted->actions(), FloatsNear(actions));

  act.set_sample(true);
  act.set_seed(42);
  ASSERT_THAT(local->Act(states, both, false, 42, &actions), IsOk());
  auto s1 = client_->Act(act);
  auto s2 = client_->Act(act);
  ASSERT_THAT(s1, IsOk());
  ASSERT_THAT(s2, IsOk());
  EXPECT_THAT(s1->actions(), FloatsNear(actions));
  EXPECT_THAT(s2->actions(), FloatsNear(actions));
  act.set_seed(43);
  auto s3 = client_->Act(act);
  ASSERT_THAT(s3, IsOk());
  EXPECT_NE(std::vector<float>(s3->actions().begin(), s3->actions().end()),
            actions);

  // ListModels and GetModelMetadata
  auto list = client_->ListModels();
  ASSERT_THAT(list, IsOk());
  ASSERT_EQ(list->models_size(), 1);
  EXPECT_EQ(list->models(0).name(), "hopper");
  EXPECT_EQ(list->models(0).env_id(), "Hopper-v4");
  EXPECT_EQ(list->models(0).latest_version(), 3);
  auto meta = client_->GetModelMetadata("hopper");
  ASSERT_THAT(meta, IsOk());
  EXPECT_EQ(meta->model_spec().version(), 3);
  EXPECT_EQ(meta->obs_dim(), 11);
  EXPECT_EQ(meta->act_dim(), 3);
  EXPECT_EQ(meta->embedding_dim(), 4);
  EXPECT_THAT(meta->loaded_versions(), ::testing::ElementsAre(3));
  EXPECT_EQ(meta->manifest().name(), "hopper");
  EXPECT_EQ(meta->manifest().provenance().command_line(),
            "tests/serving/test_bundle.cc");
  EXPECT_EQ(meta->limits().max_steps_per_trajectory(), 1000);
  EXPECT_EQ(meta->limits().max_message_bytes(), 64 << 20);
}

TEST_F(ServerEndToEndTest, HealthAndReflectionAnswer) {
  WriteRepository({SpecFor("hopper", 1)});
  StartServer();
  using Serving = grpc::health::v1::HealthCheckResponse;
  EXPECT_THAT(client_->Health(""), IsOkAndHolds(Serving::SERVING));
  EXPECT_THAT(client_->Health("vte.v1.VteService"),
              IsOkAndHolds(Serving::SERVING));
  EXPECT_THAT(client_->Health("no.such.Service"),
              StatusIs(Code::kNotFound, ""));

  // grpc.reflection.v1alpha through a generic stub: list_services, then the
  // file that defines vte.v1.VteService
  grpc::GenericStub stub(client_->channel());
  grpc::CompletionQueue cq;
  grpc::ClientContext context;
  auto call = stub.PrepareCall(
      &context,
      "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", &cq);
  auto await = [&cq](intptr_t tag) {
    void* got = nullptr;
    bool ok = false;
    EXPECT_TRUE(cq.Next(&got, &ok));
    EXPECT_EQ(reinterpret_cast<intptr_t>(got), tag);
    return ok;
  };
  auto bytes_of = [](const std::string& s) {
    grpc::Slice slice(s);
    return grpc::ByteBuffer(&slice, 1);
  };
  auto read = [&](intptr_t tag) {
    grpc::ByteBuffer buffer;
    call->Read(&buffer, reinterpret_cast<void*>(tag));
    EXPECT_TRUE(await(tag));
    std::vector<grpc::Slice> slices;
    EXPECT_TRUE(buffer.Dump(&slices).ok());
    std::string out;
    for (const grpc::Slice& s : slices) {
      out.append(reinterpret_cast<const char*>(s.begin()), s.size());
    }
    return out;
  };
  call->StartCall(reinterpret_cast<void*>(1));
  ASSERT_TRUE(await(1));
  // ServerReflectionRequest { list_services (7): "" }
  call->Write(bytes_of(std::string("\x3a\x00", 2)), reinterpret_cast<void*>(2));
  ASSERT_TRUE(await(2));
  google::protobuf::UnknownFieldSet response;
  ASSERT_TRUE(response.ParseFromString(read(3)));
  std::vector<std::string> services;
  for (int i = 0; i < response.field_count(); ++i) {
    if (response.field(i).number() != 6) continue;  // list_services_response
    google::protobuf::UnknownFieldSet list;
    ASSERT_TRUE(list.ParseFromString(response.field(i).length_delimited()));
    for (int j = 0; j < list.field_count(); ++j) {
      google::protobuf::UnknownFieldSet service;
      ASSERT_TRUE(service.ParseFromString(list.field(j).length_delimited()));
      services.push_back(service.field(0).length_delimited());
    }
  }
  EXPECT_THAT(services, ::testing::IsSupersetOf(
                            {"vte.v1.VteService", "grpc.health.v1.Health"}));

  // { file_containing_symbol (4): "vte.v1.VteService" }
  const std::string symbol = "vte.v1.VteService";
  call->Write(
      bytes_of(std::string("\x22") + static_cast<char>(symbol.size()) + symbol),
      reinterpret_cast<void*>(4));
  ASSERT_TRUE(await(4));
  response.Clear();
  ASSERT_TRUE(response.ParseFromString(read(5)));
  bool found = false;
  for (int i = 0; i < response.field_count(); ++i) {
    if (response.field(i).number() != 4) continue;  // file_descriptor_response
    google::protobuf::UnknownFieldSet files;
    ASSERT_TRUE(files.ParseFromString(response.field(i).length_delimited()));
    for (int j = 0; j < files.field_count(); ++j) {
      google::protobuf::FileDescriptorProto file;
      ASSERT_TRUE(file.ParseFromString(files.field(j).length_delimited()));
      if (file.name() != "vte/v1/vte_service.proto") continue;
      found = true;
      ASSERT_EQ(file.service_size(), 1);
      std::vector<std::string> methods;
      for (const auto& m : file.service(0).method())
        methods.push_back(m.name());
      EXPECT_THAT(methods, ::testing::ElementsAre(
                               "Embed", "Classify", "PredictReturn", "Act",
                               "ListModels", "GetModelMetadata", "ReloadModels",
                               "Search", "StreamEmbed"));
    }
  }
  EXPECT_TRUE(found);
  call->WritesDone(reinterpret_cast<void*>(6));
  ASSERT_TRUE(await(6));
  grpc::Status status;
  call->Finish(&status, reinterpret_cast<void*>(7));
  ASSERT_TRUE(await(7));
  EXPECT_TRUE(status.ok()) << status.error_message();
}

TEST_F(ServerEndToEndTest, MetricsEndpointCountsTrafficByMethodModelAndCode) {
  WriteRepository({SpecFor("hopper", 2)});
  StartServer();
  v1::ActRequest act;
  act.mutable_model_spec()->set_name("hopper");
  act.set_num_states(1);
  for (int i = 0; i < 11; ++i) act.add_states(0.1f);
  for (int i = 0; i < 4; ++i) act.add_embeddings(0.0f);
  for (int i = 0; i < 5; ++i) ASSERT_THAT(client_->Act(act), IsOk());
  act.add_states(1.0f);
  EXPECT_THAT(client_->Act(act), StatusIs(Code::kInvalidArgument, "states"));
  act.mutable_model_spec()->set_name("someone-elses-model");
  EXPECT_THAT(client_->Act(act),
              StatusIs(Code::kNotFound, "someone-elses-model"));
  ASSERT_THAT(client_->ListModels(), IsOk());

  auto text = HttpGet(server_->metrics_port(), "/metrics");
  ASSERT_THAT(text, IsOk());
  EXPECT_THAT(
      *text,
      HasSubstr(
          "vte_requests_total{code=\"OK\",method=\"Act\",model=\"hopper\"} 5"));
  EXPECT_THAT(
      *text,
      HasSubstr("vte_requests_total{code=\"INVALID_ARGUMENT\",method=\"Act\","
                "model=\"hopper\"} 1"));
  EXPECT_THAT(*text,
              HasSubstr("vte_requests_total{code=\"NOT_FOUND\",method=\"Act\","
                        "model=\"_unknown\"} 1"));
  EXPECT_THAT(*text,
              HasSubstr("vte_requests_total{code=\"OK\",method=\"ListModels\","
                        "model=\"_none\"} 1"));
  EXPECT_THAT(*text,
              HasSubstr("vte_request_duration_seconds_count{method=\"Act\","
                        "model=\"hopper\"} 6"));
  EXPECT_THAT(
      *text,
      HasSubstr("vte_inference_duration_seconds_count{method=\"Act\"} 5"));
  EXPECT_THAT(*text, HasSubstr("vte_batch_size_count{method=\"Act\"} 5"));
  EXPECT_THAT(*text, HasSubstr("vte_queue_wait_seconds_count"));
  EXPECT_THAT(*text,
              HasSubstr("vte_model_versions_loaded{model=\"hopper\"} 1"));
  EXPECT_THAT(*text, HasSubstr("vte_model_loads_total{model=\"hopper\"} 1"));
  EXPECT_THAT(*text,
              HasSubstr("vte_model_load_failures_total{model=\"hopper\"} 0"));
  EXPECT_THAT(*text, ::testing::Not(HasSubstr("someone-elses-model")));
}

// One malformed request and what it must get.
struct Malformed {
  std::string name;
  std::function<absl::Status(const client::VteClient&)> call;
  Code code;
  std::string message;
};

v1::Trajectory Good(int steps) { return MakeTrajectory(steps, 11, 3, steps); }

template <typename Mutate>
std::function<absl::Status(const client::VteClient&)> EmbedWith(Mutate mutate) {
  return [mutate](const client::VteClient& c) {
    v1::EmbedRequest r;
    r.mutable_model_spec()->set_name("hopper");
    *r.add_trajectories() = Good(3);
    mutate(r);
    return c.Embed(r).status();
  };
}

template <typename Mutate>
std::function<absl::Status(const client::VteClient&)> ActWith(Mutate mutate) {
  return [mutate](const client::VteClient& c) {
    v1::ActRequest r;
    r.mutable_model_spec()->set_name("hopper");
    r.set_num_states(2);
    for (int i = 0; i < 22; ++i) r.add_states(0.1f);
    for (int i = 0; i < 4; ++i) r.add_embeddings(0.2f);
    mutate(r);
    return c.Act(r).status();
  };
}

TEST_F(ServerEndToEndTest, GcpcModelNeedsTheRewardsAndNamesTheField) {
  TestBundleSpec gcpc = SpecFor("hopper", 1);
  gcpc.encoder = v1::ModelManifest::GCPC;
  TestBundleSpec nr = SpecFor("walker2d", 1);
  nr.encoder = v1::ModelManifest::GCPC_NR;
  WriteRepository({gcpc, nr});
  StartServer();
  v1::EmbedRequest embed;
  embed.mutable_model_spec()->set_name("hopper");
  *embed.add_trajectories() = MakeTrajectory(6, 11, 3, 1);
  EXPECT_THAT(
      client_->Embed(embed),
      StatusIs(Code::kInvalidArgument,
               "trajectories[0].rewards: 0 values, expected steps (6)"));
  v1::ClassifyRequest classify;
  classify.mutable_model_spec()->set_name("hopper");
  *classify.mutable_trajectories()->add_trajectories() = embed.trajectories(0);
  EXPECT_THAT(client_->Classify(classify),
              StatusIs(Code::kInvalidArgument,
                       "trajectories.trajectories[0].rewards: 0 values"));
  for (int t = 0; t < 6; ++t) embed.mutable_trajectories(0)->add_rewards(1.5f);
  EXPECT_THAT(client_->Embed(embed), IsOk());
  // GCPC-NR reads no reward: the same request without them is answered
  v1::EmbedRequest no_rewards;
  no_rewards.mutable_model_spec()->set_name("walker2d");
  *no_rewards.add_trajectories() = MakeTrajectory(6, 17, 6, 2);
  EXPECT_THAT(client_->Embed(no_rewards), IsOk());
  // a stream carries no rewards: refused for GCPC at its first message
  client::EmbedStream::Options options;
  options.model = "hopper";
  auto stream = client::EmbedStream::Open(*client_, options);
  ASSERT_THAT(stream, IsOk());
  EXPECT_THAT((*stream)->Close(),
              StatusIs(Code::kFailedPrecondition, "needs each step's reward"));
}

// How a stream ends whose only message is `first` (then half-closed).
absl::Status StreamStatus(const client::VteClient& client,
                          const v1::StreamEmbedRequest& first) {
  grpc::ClientContext context;
  context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(30)));
  auto stream = client.stub().StreamEmbed(&context);
  stream->Write(first);
  stream->WritesDone();
  v1::StreamEmbedResponse ignored;
  while (stream->Read(&ignored)) {
  }
  return ToAbsl(stream->Finish());
}

TEST_F(ServerEndToEndTest, SilentStreamsCloseSoonAndOneAddressCannotTakeAll) {
  WriteRepository({SpecFor("hopper", 1)});
  StartServer(
      "poll_interval_seconds: 0\n"
      "streaming { max_streams: 8 max_streams_per_peer: 2 "
      "first_message_timeout_seconds: 0.3 }\n");
  // a stream that never says which model: closed after 0.3 s, not the 60 s
  // idle timeout
  {
    grpc::ClientContext context;
    context.set_deadline(absl::ToChronoTime(absl::Now() + absl::Seconds(30)));
    const absl::Time start = absl::Now();
    auto silent = client_->stub().StreamEmbed(&context);
    v1::StreamEmbedResponse ignored;
    EXPECT_FALSE(silent->Read(&ignored));  // until the server ends it
    EXPECT_THAT(ToAbsl(silent->Finish()),
                StatusIs(Code::kDeadlineExceeded,
                         "streaming.first_message_timeout_seconds"));
    EXPECT_GE(absl::Now() - start, absl::Milliseconds(250));
    EXPECT_LT(absl::Now() - start, absl::Seconds(10));
  }

  // two streams from 127.0.0.1 are open (each answered an update)...
  client::EmbedStream::Options options;
  options.model = "hopper";
  options.update_every = 1;
  const v1::Trajectory t = MakeTrajectory(1, 11, 3, 7);
  const auto obs = absl::MakeConstSpan(t.observations().data(), 11);
  const auto act = absl::MakeConstSpan(t.actions().data(), 3);
  std::vector<std::unique_ptr<client::EmbedStream>> open;
  for (int i = 0; i < 2; ++i) {
    auto s = client::EmbedStream::Open(*client_, options);
    ASSERT_THAT(s, IsOk());
    auto update = (*s)->Send(obs, act, 1);
    ASSERT_THAT(update, IsOk());
    EXPECT_TRUE(update->has_value());
    open.push_back(*std::move(s));
  }
  // ...so a third from the same address is refused, on another channel too
  client::VteClient other(client::MakeChannel(server_->address()),
                          absl::Seconds(30));
  v1::StreamEmbedRequest first;
  first.mutable_model_spec()->set_name("hopper");
  first.set_update_every(4);
  EXPECT_THAT(
      StreamStatus(other, first),
      StatusIs(Code::kResourceExhausted, "streaming.max_streams_per_peer"));
  // one ends: the address has a slot again
  auto last = open.front()->Close();
  ASSERT_THAT(last, IsOk());
  EXPECT_EQ(last->steps(), 1);
  EXPECT_THAT(StreamStatus(other, first), IsOk());
  EXPECT_THAT(open.back()->Close(), IsOk());
  auto metrics = HttpGet(server_->metrics_port(), "/metrics");
  ASSERT_THAT(metrics, IsOk());
  EXPECT_THAT(*metrics, HasSubstr("vte_streams_closed_total{reason=\"first_"
                                  "message_timeout\"} 1"));
}

TEST_F(ServerEndToEndTest, EveryMalformedRequestGetsItsCodeAndNamesTheField) {
  TestBundleSpec no_policy = SpecFor("walker2d", 1);
  no_policy.with_policy = false;
  WriteRepository({SpecFor("hopper", 1), no_policy});
  StartServer(
      "poll_interval_seconds: 0\n"
      "limits { max_steps_per_trajectory: 50 max_trajectories_per_call: 4 "
      "max_message_bytes: 200000 }\n");
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<Malformed> cases = {
      {"unknown model",
       EmbedWith([](auto& r) { r.mutable_model_spec()->set_name("ant"); }),
       Code::kNotFound,
       "model_spec.name: model 'ant' is not served (serving: hopper, "
       "walker2d)"},
      {"unknown version",
       EmbedWith([](auto& r) { r.mutable_model_spec()->set_version(9); }),
       Code::kNotFound,
       "model_spec.version: model 'hopper' has no available version 9 "
       "(available: 1)"},
      {"negative version",
       EmbedWith([](auto& r) { r.mutable_model_spec()->set_version(-2); }),
       Code::kInvalidArgument, "model_spec.version: -2"},
      {"no model", EmbedWith([](auto& r) { r.clear_model_spec(); }),
       Code::kInvalidArgument, "model_spec.name: required"},
      {"no trajectories", EmbedWith([](auto& r) { r.clear_trajectories(); }),
       Code::kInvalidArgument, "trajectories: empty"},
      {"empty trajectory", EmbedWith([](auto& r) {
         r.mutable_trajectories(0)->set_steps(0);
         r.mutable_trajectories(0)->clear_observations();
         r.mutable_trajectories(0)->clear_actions();
       }),
       Code::kInvalidArgument, "trajectories[0].steps: 0"},
      {"over-long trajectory",
       EmbedWith([](auto& r) { *r.add_trajectories() = Good(51); }),
       Code::kResourceExhausted,
       "trajectories[1].steps: 51 exceeds the server limit "
       "max_steps_per_trajectory (50)"},
      {"too many trajectories", EmbedWith([](auto& r) {
         for (int i = 0; i < 4; ++i) *r.add_trajectories() = Good(2);
       }),
       Code::kResourceExhausted, "max_trajectories_per_call (4)"},
      {"wrong obs dims", EmbedWith([](auto& r) {
         r.mutable_trajectories(0)->add_observations(1.0f);
       }),
       Code::kInvalidArgument,
       "trajectories[0].observations: 34 values, expected steps (3) x obs_dim "
       "(11) = 33"},
      {"wrong act dims", EmbedWith([](auto& r) {
         r.mutable_trajectories(0)->mutable_actions()->RemoveLast();
       }),
       Code::kInvalidArgument, "trajectories[0].actions: 8 values"},
      {"NaN observation", EmbedWith([nan](auto& r) {
         r.mutable_trajectories(0)->set_observations(12, nan);
       }),
       Code::kInvalidArgument,
       "trajectories[0].observations[12]: NaN (step 1, dimension 1)"},
      {"infinite action", EmbedWith([inf](auto& r) {
         r.mutable_trajectories(0)->set_actions(4, -inf);
       }),
       Code::kInvalidArgument,
       "trajectories[0].actions[4]: -infinity (step 1, dimension 1)"},
      {"message over max_message_bytes", EmbedWith([](auto& r) {
         for (int i = 0; i < 60000; ++i)
           r.mutable_trajectories(0)->add_observations(1.0f);
       }),
       Code::kResourceExhausted, "Received message larger than max"},
      {"classify without input",
       [](const client::VteClient& c) {
         v1::ClassifyRequest r;
         r.mutable_model_spec()->set_name("hopper");
         return c.Classify(r).status();
       },
       Code::kInvalidArgument, "input: set one of trajectories or embeddings"},
      {"predict-return without input",
       [](const client::VteClient& c) {
         v1::PredictReturnRequest r;
         r.mutable_model_spec()->set_name("hopper");
         return c.PredictReturn(r).status();
       },
       Code::kInvalidArgument, "input: set one of trajectories or embeddings"},
      {"classify with bad embeddings",
       [](const client::VteClient& c) {
         v1::ClassifyRequest r;
         r.mutable_model_spec()->set_name("hopper");
         r.mutable_embeddings()->set_count(2);
         for (int i = 0; i < 7; ++i) r.mutable_embeddings()->add_values(0.0f);
         return c.Classify(r).status();
       },
       Code::kInvalidArgument,
       "embeddings.values: 7 values, expected count (2) x embedding_dim (4) = "
       "8"},
      {"classify with a NaN trajectory",
       [nan](const client::VteClient& c) {
         v1::ClassifyRequest r;
         r.mutable_model_spec()->set_name("hopper");
         *r.mutable_trajectories()->add_trajectories() = Good(2);
         r.mutable_trajectories()->mutable_trajectories(0)->set_actions(0, nan);
         return c.Classify(r).status();
       },
       Code::kInvalidArgument, "trajectories.trajectories[0].actions[0]: NaN"},
      {"predict-return with infinite embedding",
       [inf](const client::VteClient& c) {
         v1::PredictReturnRequest r;
         r.mutable_model_spec()->set_name("hopper");
         r.mutable_embeddings()->set_count(1);
         for (int i = 0; i < 4; ++i)
           r.mutable_embeddings()->add_values(i == 2 ? inf : 0.0f);
         return c.PredictReturn(r).status();
       },
       Code::kInvalidArgument, "embeddings.values[2]: +infinity"},
      {"act without states", ActWith([](auto& r) { r.set_num_states(0); }),
       Code::kInvalidArgument, "num_states: 0"},
      {"act with wrong state dims",
       ActWith([](auto& r) { r.add_states(0.0f); }), Code::kInvalidArgument,
       "states: 23 values, expected num_states (2) x obs_dim (11) = 22"},
      {"act with wrong embedding dims",
       ActWith([](auto& r) { r.add_embeddings(0.0f); }), Code::kInvalidArgument,
       "embeddings: 5 values"},
      {"act with NaN state", ActWith([nan](auto& r) { r.set_states(13, nan); }),
       Code::kInvalidArgument, "states[13]: NaN (state 1, dimension 2)"},
      {"act on a model without a policy", ActWith([](auto& r) {
         r.mutable_model_spec()->set_name("walker2d");
         r.clear_states();
         for (int i = 0; i < 34; ++i) r.add_states(0.1f);
       }),
       Code::kFailedPrecondition, "no policy"},
      {"metadata of an unknown model",
       [](const client::VteClient& c) {
         return c.GetModelMetadata("ant").status();
       },
       Code::kNotFound, "model_spec.name: model 'ant'"},
  };
  for (const Malformed& m : cases) {
    SCOPED_TRACE(m.name);
    EXPECT_THAT(m.call(*client_), StatusIs(m.code, m.message));
  }
  // none of it hurt the server
  EXPECT_THAT(EmbedWith([](auto&) {})(*client_), IsOk());
  EXPECT_THAT(ActWith([](auto&) {})(*client_), IsOk());
  EXPECT_THAT(server_->Log(), HasSubstr("event=request_failed"));
  EXPECT_THAT(server_->Log(), ::testing::Not(HasSubstr("code=INTERNAL")));
}

TEST_F(ServerEndToEndTest, PythonClientCallsEveryRpc) {
  const std::string python = "/usr/bin/python3";
  if (RunCommand({python, "-c", "import grpc, grpc_tools"}).exit_code != 0) {
    GTEST_SKIP() << "no python3 with grpcio and grpc_tools (apt-get install "
                    "python3-grpcio "
                    "python3-grpc-tools)";
  }
  WriteRepository({SpecFor("hopper", 1)});
  StartServer();
  const char* src = VTE_SOURCE_ROOT;
  const std::string work = dir_ + "/python";
  std::filesystem::create_directories(work);
  CommandResult r = RunCommand(
      {python, std::string(src) + "/tests/serving/python_client.py", "--target",
       server_->address(), "--admin_target", server_->admin_address(),
       "--proto_root", std::string(src) + "/proto", "--work", work, "--model",
       "hopper"});
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_THAT(r.out, HasSubstr("PYTHON CLIENT OK")) << r.err;
}

}  // namespace
}  // namespace vte::testing
