#!/usr/bin/python3
"""A Python client of vte-server, as another team would write one.

Generates stubs from the project's .proto files (grpc_tools, Debian's
python3-grpc-tools) into a temporary folder, then calls every RPC of
vte.v1.VteService and grpc.health.v1.Health and checks the answers and the
error codes. Prints "PYTHON CLIENT OK" at the end; any failure raises.

usage: python_client.py --target 127.0.0.1:PORT --admin_target 127.0.0.1:PORT
                        --proto_root <repo>/proto --work <tmp dir> --model hopper
(--admin_target: the admin listener, where ReloadModels is answered)
"""

import argparse
import math
import os
import shutil
import subprocess
import sys


def generate_stubs(proto_root, out):
    # grpc/health/v1 would shadow grpcio's own `grpc` package: generate the
    # health messages under another module path (the wire names are kept).
    src = os.path.join(out, "src")
    os.makedirs(os.path.join(src, "vte_probe"), exist_ok=True)
    shutil.copy(os.path.join(proto_root, "grpc/health/v1/health.proto"),
                os.path.join(src, "vte_probe/health.proto"))
    protos = ["vte/v1/vte_service.proto", "vte/v1/model_manifest.proto",
              "vte/v1/pipeline_config.proto", "vte/v1/gcpc_config.proto",
              "vte/v1/checkpoint.proto", "vte_probe/health.proto"]
    cmd = [sys.executable, "-m", "grpc_tools.protoc", "-I" + src, "-I" + proto_root,
           "--python_out=" + out, "--grpc_python_out=" + out] + protos
    subprocess.run(cmd, check=True)
    sys.path.insert(0, out)


def expect_error(fn, code, substring):
    import grpc
    try:
        fn()
    except grpc.RpcError as e:
        assert e.code() == code, f"expected {code}, got {e.code()}: {e.details()}"
        assert substring in e.details(), f"'{substring}' not in '{e.details()}'"
        return
    raise AssertionError(f"expected {code} ({substring}), got OK")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--target", required=True)
    parser.add_argument("--admin_target", required=True)
    parser.add_argument("--proto_root", required=True)
    parser.add_argument("--work", required=True)
    parser.add_argument("--model", default="hopper")
    args = parser.parse_args()
    generate_stubs(args.proto_root, args.work)

    import grpc
    from vte.v1 import vte_service_pb2 as pb
    from vte.v1 import vte_service_pb2_grpc as pb_grpc
    from vte_probe import health_pb2, health_pb2_grpc

    channel = grpc.insecure_channel(args.target)
    stub = pb_grpc.VteServiceStub(channel)
    health = health_pb2_grpc.HealthStub(channel)
    spec = pb.ModelSpec(name=args.model)

    status = health.Check(health_pb2.HealthCheckRequest(service="vte.v1.VteService"),
                          timeout=10).status
    assert status == health_pb2.HealthCheckResponse.SERVING, status

    models = stub.ListModels(pb.ListModelsRequest(), timeout=10)
    names = [m.name for m in models.models]
    assert args.model in names, names

    meta = stub.GetModelMetadata(pb.GetModelMetadataRequest(model_spec=spec), timeout=10)
    obs_dim, act_dim, dim = meta.obs_dim, meta.act_dim, meta.embedding_dim
    assert meta.model_spec.version >= 1
    assert meta.manifest.name == args.model
    assert meta.limits.max_steps_per_trajectory >= 1
    levels = list(meta.level_names)

    def trajectory(steps, offset):
        return pb.Trajectory(
            steps=steps,
            observations=[math.sin(0.1 * i + offset) for i in range(steps * obs_dim)],
            actions=[math.cos(0.2 * i + offset) * 0.5 for i in range(steps * act_dim)])

    trajs = [trajectory(5, 0.0), trajectory(9, 1.0)]
    emb = stub.Embed(pb.EmbedRequest(model_spec=spec, trajectories=trajs), timeout=10)
    assert emb.model_spec.version == meta.model_spec.version
    assert emb.embedding_dim == dim and len(emb.embeddings) == 2
    assert all(len(e.mean) == dim and len(e.log_variance) == dim for e in emb.embeddings)
    flat = [x for e in emb.embeddings for x in e.mean]

    by_traj = stub.Classify(pb.ClassifyRequest(
        model_spec=spec, trajectories=pb.TrajectoryList(trajectories=trajs)), timeout=10)
    by_emb = stub.Classify(pb.ClassifyRequest(
        model_spec=spec, embeddings=pb.EmbeddingList(count=2, values=flat)), timeout=10)
    assert list(by_traj.level_names) == levels
    for a, b in zip(by_traj.classifications, by_emb.classifications):
        assert a.level == b.level and a.level_name == levels[a.level]
        assert abs(sum(a.probabilities) - 1.0) < 1e-4
        assert all(abs(x - y) < 1e-5 for x, y in zip(a.probabilities, b.probabilities))

    r1 = stub.PredictReturn(pb.PredictReturnRequest(
        model_spec=spec, trajectories=pb.TrajectoryList(trajectories=trajs)), timeout=10)
    r2 = stub.PredictReturn(pb.PredictReturnRequest(
        model_spec=spec, embeddings=pb.EmbeddingList(count=2, values=flat)), timeout=10)
    assert len(r1.returns) == 2
    assert all(abs(x - y) <= 1e-4 * max(1.0, abs(x)) for x, y in zip(r1.returns, r2.returns))

    states = [0.1 * i for i in range(3 * obs_dim)]
    act = stub.Act(pb.ActRequest(model_spec=spec, num_states=3, states=states,
                                 embeddings=flat[:dim]), timeout=10)
    assert act.act_dim == act_dim and len(act.actions) == 3 * act_dim
    assert all(-1.0 <= a <= 1.0 for a in act.actions)
    s1 = stub.Act(pb.ActRequest(model_spec=spec, num_states=3, states=states,
                                embeddings=flat[:dim], sample=True, seed=11), timeout=10)
    s2 = stub.Act(pb.ActRequest(model_spec=spec, num_states=3, states=states,
                                embeddings=flat[:dim], sample=True, seed=11), timeout=10)
    assert list(s1.actions) == list(s2.actions)
    assert list(s1.actions) != list(act.actions)

    # Search: answered from the bundle's index, or refused without one
    try:
        found = stub.Search(pb.SearchRequest(
            model_spec=spec, k=3, trajectories=pb.TrajectoryList(trajectories=trajs)),
            timeout=10)
        assert len(found.results) == 2, found
        assert all(len(r.neighbors) <= 3 for r in found.results)
    except grpc.RpcError as e:
        assert e.code() == grpc.StatusCode.FAILED_PRECONDITION, e
        assert "search index" in e.details(), e.details()
    expect_error(lambda: stub.Search(pb.SearchRequest(
        model_spec=spec, k=0, embeddings=pb.EmbeddingList(count=1, values=flat[:dim])),
        timeout=10), grpc.StatusCode.INVALID_ARGUMENT, "k: 0")

    # StreamEmbed: one step per message, an update every 2 steps, the final
    # update equals Embed of the whole trajectory
    whole = trajs[0]

    def steps():
        yield pb.StreamEmbedRequest(model_spec=spec, update_every=2)
        for t in range(whole.steps):
            yield pb.StreamEmbedRequest(
                steps=1,
                observations=whole.observations[t * obs_dim:(t + 1) * obs_dim],
                actions=whole.actions[t * act_dim:(t + 1) * act_dim])

    updates = list(stub.StreamEmbed(steps(), timeout=30))
    assert [u.steps for u in updates] == [2, 4, 5], [u.steps for u in updates]
    assert [u.final for u in updates] == [False, False, True]
    final = updates[-1]
    assert final.model_spec.version == meta.model_spec.version
    assert all(abs(x - y) < 1e-5 for x, y in zip(final.embedding.mean, emb.embeddings[0].mean))
    assert final.classification.level_name == levels[final.classification.level]
    bad = iter([pb.StreamEmbedRequest(model_spec=spec, update_every=0)])
    expect_error(lambda: list(stub.StreamEmbed(bad, timeout=10)),
                 grpc.StatusCode.INVALID_ARGUMENT, "update_every")

    # an admin RPC: refused on the plaintext data plane, answered on the
    # admin listener
    expect_error(lambda: stub.ReloadModels(pb.ReloadModelsRequest(), timeout=60),
                 grpc.StatusCode.PERMISSION_DENIED, "admin RPC")
    admin = pb_grpc.VteServiceStub(grpc.insecure_channel(args.admin_target))
    reload = admin.ReloadModels(pb.ReloadModelsRequest(), timeout=60)
    assert len(reload.changes) == 0, reload

    # error codes, with the field named
    expect_error(lambda: stub.Act(pb.ActRequest(model_spec=pb.ModelSpec(name="nope"),
                                                num_states=1), timeout=10),
                 grpc.StatusCode.NOT_FOUND, "model 'nope'")
    expect_error(lambda: stub.Embed(pb.EmbedRequest(
        model_spec=spec, trajectories=[pb.Trajectory(steps=2, observations=[1.0],
                                                     actions=[])]), timeout=10),
                 grpc.StatusCode.INVALID_ARGUMENT, "trajectories[0].observations")
    expect_error(lambda: stub.Classify(pb.ClassifyRequest(model_spec=spec), timeout=10),
                 grpc.StatusCode.INVALID_ARGUMENT, "input")
    nan_traj = trajectory(2, 0.0)
    nan_traj.actions[1] = float("nan")
    expect_error(lambda: stub.PredictReturn(pb.PredictReturnRequest(
        model_spec=spec, trajectories=pb.TrajectoryList(trajectories=[nan_traj])), timeout=10),
                 grpc.StatusCode.INVALID_ARGUMENT, "trajectories.trajectories[0].actions[1]: NaN")
    print("PYTHON CLIENT OK")


if __name__ == "__main__":
    main()
