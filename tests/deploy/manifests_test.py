#!/usr/bin/python3
"""The Dockerfile, deploy/docker-compose.yml, the Prometheus config, the
Kubernetes manifests and the Grafana dashboard agree with the server config
(deploy/server.pbtxt) and with the code: ports, the health service name,
the config path, the model repository path, the image name, the metric
names.
  manifests_test.py --source <repository root>"""
import argparse
import json
import os
import posixpath
import re
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from deploy_config import Dockerfile, Repo, flag_value, port_of, text_proto_fields  # noqa: E402

REPO = None


def seconds(text):
    m = re.fullmatch(r"(\d+(?:\.\d+)?)(s|m)", str(text))
    if not m:
        raise ValueError("not a duration: %r" % text)
    return float(m.group(1)) * (60 if m.group(2) == "m" else 1)


def cpu(text):
    text = str(text)
    return float(text[:-1]) / 1000 if text.endswith("m") else float(text)


def mebibytes(text):
    units = {"Ki": 1 / 1024, "Mi": 1, "Gi": 1024}
    m = re.fullmatch(r"(\d+)(Ki|Mi|Gi)", str(text))
    if not m:
        raise ValueError("not a memory quantity: %r" % text)
    return int(m.group(1)) * units[m.group(2)]


class DeployTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.repo = REPO
        cls.config = REPO.server_config()
        cls.grpc_port = port_of(cls.config["listen_address"])
        cls.metrics_port = port_of(cls.config["metrics_address"])
        cls.repository = cls.config["model_repository"]
        cls.image = REPO.image()
        cls.docker = REPO.dockerfile()
        cls.runtime = cls.docker.stage("runtime")
        cls.workdir = Dockerfile.all(cls.runtime, "WORKDIR")[-1]
        cls.cmd = Dockerfile.exec_form(Dockerfile.all(cls.runtime, "CMD")[-1])
        cls.config_path = flag_value(cls.cmd, "--config")
        cls.compose = REPO.yaml("deploy/docker-compose.yml")
        cls.services = cls.compose["services"]
        cls.k8s = {}
        for name in os.listdir(REPO.path("deploy/k8s")):
            if name.endswith(".yaml") and name != "kustomization.yaml":
                for doc in REPO.yaml_all("deploy/k8s/" + name):
                    cls.k8s[(doc["kind"], doc["metadata"]["name"])] = doc
        cls.models = REPO.model_names()
        cls.drain = float(cls.config.get("drain_notice_seconds", 0)) + float(
            cls.config.get("shutdown_grace_seconds", 10))

    def deployment(self):
        return self.k8s[("Deployment", "vte-server")]

    def server_container(self):
        containers = self.deployment()["spec"]["template"]["spec"]["containers"]
        return next(c for c in containers if c["name"] == "vte-server")


class ServerConfigTest(DeployTest):
    def test_addresses_listen_on_every_interface(self):
        # in a container, a loopback address is unreachable from outside
        self.assertTrue(self.config["listen_address"].startswith("0.0.0.0:"))
        self.assertTrue(self.config["metrics_address"].startswith("0.0.0.0:"))
        self.assertNotEqual(self.grpc_port, self.metrics_port)

    def test_model_repository_is_the_shipped_folder(self):
        self.assertTrue(os.path.isfile(REPO.path(posixpath.join(self.repository, "models.pbtxt"))))
        self.assertGreater(len(self.models), 0)


class DockerfileTest(DeployTest):
    def test_build_stage_runs_the_ci_scripts(self):
        build = self.docker.stage("build")
        self.assertTrue(build["from"].startswith("debian:bookworm"))
        runs = " ".join(Dockerfile.all(build, "RUN"))
        self.assertIn("./scripts/install-deps.sh", runs)
        self.assertIn("./scripts/build.sh", runs)
        # and CI runs the same two: .ci/run -> install-deps.sh, test.sh -> build.sh
        self.assertIn("./scripts/install-deps.sh", REPO.read(".ci/run"))
        self.assertIn("./scripts/test.sh", REPO.read(".ci/run"))
        self.assertIn("scripts/build.sh", REPO.read("scripts/test.sh"))
        for target in ("vte-trainer", "vte-server", "vte-client"):
            self.assertIn(target, runs)

    def test_runtime_stage(self):
        self.assertTrue(self.runtime["from"].startswith("debian:bookworm"))
        runs = " ".join(Dockerfile.all(self.runtime, "RUN"))
        self.assertIn("/tmp/runtime-packages.txt", runs)
        self.assertIn("deploy/runtime-packages.txt /tmp/runtime-packages.txt",
                      Dockerfile.all(self.runtime, "COPY"))

    def test_exposes_the_configured_ports(self):
        exposed = {int(p.split("/")[0]) for e in Dockerfile.all(self.runtime, "EXPOSE")
                   for p in e.split()}
        self.assertEqual(exposed, {self.grpc_port, self.metrics_port})

    def test_healthcheck_probes_the_grpc_port(self):
        (check,) = Dockerfile.all(self.runtime, "HEALTHCHECK")
        argv = Dockerfile.exec_form(check[check.index("CMD") + 3:])
        self.assertEqual(argv[:2], ["vte-client", "health"])
        self.assertEqual(flag_value(argv, "--server"), "localhost:%d" % self.grpc_port)

    def test_command_config_and_models_are_in_the_image(self):
        self.assertEqual(self.cmd[0], "vte-server")
        copies = [c.split() for c in Dockerfile.all(self.runtime, "COPY")
                  if not c.startswith("--from")]
        dests = {posixpath.normpath(posixpath.join(self.workdir, d)): s for s, d in copies}
        config = posixpath.normpath(posixpath.join(self.workdir, self.config_path))
        self.assertEqual(dests.get(config), "deploy/server.pbtxt")
        models = posixpath.normpath(posixpath.join(self.workdir, self.repository))
        self.assertEqual(dests.get(models), "models/")
        self.assertIn(posixpath.join(self.workdir, "configs"), dests)

    def test_runs_as_a_non_root_user(self):
        user = Dockerfile.all(self.runtime, "USER")[-1]
        uid = user.split(":")[0]
        self.assertTrue(uid.isdigit(), "numeric, so Kubernetes can check runAsNonRoot")
        self.assertNotEqual(int(uid), 0)

    def test_dockerignore_keeps_what_the_image_copies(self):
        ignored = [l.strip().rstrip("/") for l in REPO.read(".dockerignore").splitlines()
                   if l.strip() and not l.startswith("#")]
        sources = ["CMakeLists.txt", "proto", "vte", "trainer", "server", "client",
                   "tests", "bench", "scripts", "configs", "models", "artifacts/level-policies",
                   "deploy/server.pbtxt", "deploy/runtime-packages.txt"]
        for stage in self.docker.stages:
            for c in Dockerfile.all(stage, "COPY"):
                if not c.startswith("--from"):
                    self.assertIn(c.split()[0].rstrip("/"), sources + ["scripts/install-deps.sh"])
        for s in sources:
            self.assertNotIn(s, ignored)
        self.assertIn("build", ignored)
        self.assertIn(".git", ignored)


class ComposeTest(DeployTest):
    def test_server_service(self):
        s = self.services["vte-server"]
        self.assertEqual(s["image"], self.image)
        self.assertEqual(os.path.normpath(os.path.join(REPO.path("deploy"), s["build"]["context"])),
                         os.path.normpath(REPO.source))
        self.assertEqual(s["command"], self.cmd)
        published = {int(str(p).split(":")[-1]) for p in s["ports"]}
        self.assertEqual(published, {self.grpc_port, self.metrics_port})
        check = s["healthcheck"]["test"]
        self.assertEqual(check[:3], ["CMD", "vte-client", "health"])
        self.assertEqual(flag_value(check, "--server"), "localhost:%d" % self.grpc_port)
        self.assertGreater(seconds(s["stop_grace_period"]), self.drain)

    def test_models_folder_is_mounted_as_the_repository(self):
        s = self.services["vte-server"]
        mounts = {v["target"]: v for v in s["volumes"]}
        target = posixpath.normpath(posixpath.join(self.workdir, self.repository))
        self.assertIn(target, mounts)
        source = os.path.normpath(os.path.join(REPO.path("deploy"), mounts[target]["source"]))
        self.assertEqual(source, os.path.normpath(REPO.path(self.repository)))

    def test_prometheus_service_uses_the_project_config(self):
        p = self.services["prometheus"]
        mounts = {v["target"]: v["source"] for v in p["volumes"] if isinstance(v, dict)}
        self.assertEqual(os.path.normpath(os.path.join(
            REPO.path("deploy"), mounts["/etc/prometheus/prometheus.yml"])),
            os.path.normpath(REPO.path("deploy/prometheus/prometheus.yml")))
        self.assertIn("--config.file=/etc/prometheus/prometheus.yml", p["command"])

    def test_rollout_client(self):
        r = self.services["rollout"]
        self.assertEqual(r["image"], self.image)
        self.assertEqual(r["depends_on"]["vte-server"]["condition"], "service_healthy")
        script = r["command"][0]
        self.assertIn("vte-client rollout", script)
        argv = script.split()
        self.assertEqual(flag_value(argv, "--server"), "vte-server:%d" % self.grpc_port)
        self.assertIn(flag_value(argv, "--model"), self.models)
        # the level policies are in the repository and copied into the image
        policies = flag_value(argv, "--policies")
        self.assertTrue(os.path.isdir(REPO.path(policies)), policies)
        copied = [c.split()[1] for c in Dockerfile.all(self.runtime, "COPY") if not c.startswith("--from")]
        self.assertTrue(any((posixpath.normpath(policies) + "/").startswith(posixpath.normpath(d) + "/")
                            for d in copied), "%s is not copied into the image" % policies)

    def test_grafana_mounts_exist(self):
        for v in self.services["grafana"]["volumes"]:
            self.assertTrue(os.path.exists(os.path.join(REPO.path("deploy"), v["source"])), v)


class PrometheusConfigTest(DeployTest):
    def test_scrapes_the_compose_server_metrics_port(self):
        config = REPO.yaml("deploy/prometheus/prometheus.yml")
        (job,) = config["scrape_configs"]
        self.assertEqual(job.get("metrics_path", "/metrics"), "/metrics")
        targets = [t for sc in job["static_configs"] for t in sc["targets"]]
        self.assertEqual(targets, ["vte-server:%d" % self.metrics_port])
        self.assertIn("vte-server", self.services)


class KubernetesTest(DeployTest):
    def test_configmap_holds_the_server_config(self):
        data = self.k8s[("ConfigMap", "vte-server-config")]["data"]
        self.assertEqual(data["server.pbtxt"], REPO.read("deploy/server.pbtxt"))

    def test_deployment_reads_the_configmap(self):
        pod = self.deployment()["spec"]["template"]["spec"]
        c = self.server_container()
        self.assertEqual(c["image"], self.image)
        self.assertEqual(c["command"], ["vte-server"])
        config = flag_value(c["args"], "--config")
        volumes = {v["name"]: v for v in pod["volumes"]}
        mount = next(m for m in c["volumeMounts"]
                     if "configMap" in volumes[m["name"]]
                     and config.startswith(m["mountPath"].rstrip("/") + "/"))
        cm_name = volumes[mount["name"]]["configMap"]["name"]
        key = config[len(mount["mountPath"].rstrip("/")) + 1:]
        self.assertIn(key, self.k8s[("ConfigMap", cm_name)]["data"])
        # the bundles baked into the image are the repository
        self.assertEqual(c["workingDir"], self.workdir)
        self.assertFalse(any(m["mountPath"].startswith(posixpath.join(self.workdir, self.repository))
                             for m in c["volumeMounts"]))

    def test_ports_and_grpc_probes(self):
        c = self.server_container()
        ports = {p["name"]: p["containerPort"] for p in c["ports"]}
        self.assertEqual(ports, {"grpc": self.grpc_port, "metrics": self.metrics_port})
        service = REPO.health_service_name()
        self.assertEqual(c["readinessProbe"]["grpc"], {"port": self.grpc_port, "service": service})
        for probe in ("livenessProbe", "startupProbe"):
            self.assertEqual(c[probe]["grpc"]["port"], self.grpc_port)
            self.assertIn(c[probe]["grpc"].get("service", ""), ("", service))
        annotations = self.deployment()["spec"]["template"]["metadata"]["annotations"]
        self.assertEqual(annotations["prometheus.io/port"], str(self.metrics_port))
        self.assertEqual(annotations["prometheus.io/path"], "/metrics")

    def test_pod_outlives_the_drain_and_runs_as_the_image_user(self):
        pod = self.deployment()["spec"]["template"]["spec"]
        self.assertGreater(pod["terminationGracePeriodSeconds"], self.drain)
        uid = Dockerfile.all(self.runtime, "USER")[-1].split(":")[0]
        self.assertTrue(pod["securityContext"]["runAsNonRoot"])
        self.assertEqual(pod["securityContext"]["runAsUser"], int(uid))

    def test_resources(self):
        r = self.server_container()["resources"]
        self.assertLessEqual(cpu(r["requests"]["cpu"]), cpu(r["limits"]["cpu"]))
        self.assertLessEqual(mebibytes(r["requests"]["memory"]), mebibytes(r["limits"]["memory"]))
        # one core per inference worker at most is useful
        workers = int(self.config.get("worker_threads", 2)) * int(
            self.config.get("torch_threads_per_worker", 1))
        self.assertLessEqual(cpu(r["limits"]["cpu"]), workers)

    def test_headless_service_selects_the_pods(self):
        svc = self.k8s[("Service", "vte-server")]["spec"]
        self.assertEqual(svc["clusterIP"], "None")
        labels = self.deployment()["spec"]["template"]["metadata"]["labels"]
        for k, v in svc["selector"].items():
            self.assertEqual(labels.get(k), v)
        self.assertEqual(self.deployment()["spec"]["selector"]["matchLabels"], svc["selector"])
        ports = {p["name"]: p for p in self.server_container()["ports"]}
        for p in svc["ports"]:
            self.assertEqual(p["port"], ports[p["targetPort"]]["containerPort"])

    def test_hpa_scales_the_deployment(self):
        hpa = self.k8s[("HorizontalPodAutoscaler", "vte-server")]["spec"]
        ref = hpa["scaleTargetRef"]
        self.assertEqual((ref["kind"], ref["name"]), ("Deployment", "vte-server"))
        self.assertLessEqual(1, hpa["minReplicas"])
        self.assertLessEqual(hpa["minReplicas"], hpa["maxReplicas"])
        self.assertIn("requests", self.server_container()["resources"])

    def test_indexed_embedding_job(self):
        job = self.k8s[("Job", "vte-embed-hopper")]["spec"]
        self.assertEqual(job["completionMode"], "Indexed")
        pod = job["template"]["spec"]
        (c,) = pod["containers"]
        self.assertEqual(c["image"], self.image)
        self.assertEqual(c["command"], ["vte-client"])
        args = c["args"]
        self.assertEqual(args[0], "embed")
        self.assertEqual(int(flag_value(args, "--shard_count")), job["completions"])
        env = {e["name"]: e for e in c["env"]}
        shard = re.fullmatch(r"\$\((\w+)\)", flag_value(args, "--shard_index")).group(1)
        self.assertEqual(env[shard]["valueFrom"]["fieldRef"]["fieldPath"],
                         "metadata.annotations['batch.kubernetes.io/job-completion-index']")
        self.assertIn("$(%s)" % shard, flag_value(args, "--out"))
        service = self.k8s[("Service", "vte-server")]["metadata"]["name"]
        self.assertEqual(flag_value(args, "--server"),
                         "dns:///%s.$(POD_NAMESPACE).svc.cluster.local:%d" % (service, self.grpc_port))
        self.assertEqual(env["POD_NAMESPACE"]["valueFrom"]["fieldRef"]["fieldPath"], "metadata.namespace")
        self.assertIn(flag_value(args, "--model"), self.models)
        mounts = [m["mountPath"].rstrip("/") + "/" for m in c["volumeMounts"]]
        for flag in ("--dataset", "--out"):
            self.assertTrue(any(flag_value(args, flag).startswith(m) for m in mounts), flag)
        claims = {v["persistentVolumeClaim"]["claimName"] for v in pod["volumes"]}
        for claim in claims:
            pvc = self.k8s[("PersistentVolumeClaim", claim)]
            self.assertIn("ReadWriteMany", pvc["spec"]["accessModes"])
        self.assertEqual(pod["restartPolicy"], "Never")

    def test_kustomization_lists_existing_files(self):
        k = REPO.yaml("deploy/k8s/kustomization.yaml")
        for r in k["resources"]:
            self.assertTrue(os.path.isfile(REPO.path("deploy/k8s/" + r)), r)
        kinds = {d["kind"] for r in k["resources"] for d in REPO.yaml_all("deploy/k8s/" + r)}
        self.assertEqual(kinds, {"ConfigMap", "Deployment", "Service", "HorizontalPodAutoscaler"})


class GrafanaTest(DeployTest):
    def test_dashboard_queries_only_exported_metrics(self):
        dash = json.loads(REPO.read("deploy/grafana/dashboards/vte-server.json"))
        registered = REPO.metric_names()
        self.assertIn("vte_requests_total", registered)
        suffixes = {"histogram": ("_bucket", "_sum", "_count"), "counter": ("",), "gauge": ("",)}
        allowed = {n + s for n, t in registered.items() for s in suffixes[t]}
        used = set()
        for panel in dash["panels"]:
            for t in panel["targets"]:
                used.update(re.findall(r"\bvte_\w+", t["expr"]))
        self.assertTrue(used)
        self.assertLessEqual(used, allowed)
        # every metric the server exports is on the dashboard
        self.assertEqual({u for u in used if u in registered} |
                         {u.rsplit("_", 1)[0] for u in used if u not in registered},
                         set(registered))
        job = REPO.yaml("deploy/prometheus/prometheus.yml")["scrape_configs"][0]["job_name"]
        (var,) = [v for v in dash["templating"]["list"] if v["name"] == "job"]
        self.assertEqual(var["current"]["value"], job)
        ds = REPO.yaml("deploy/grafana/provisioning/datasources/prometheus.yml")["datasources"][0]
        self.assertEqual({p["datasource"]["uid"] for p in dash["panels"]}, {ds["uid"]})


class ParserTest(unittest.TestCase):
    def test_text_proto_fields_skip_nested_messages(self):
        fields = text_proto_fields('a: "x:1"  # c\nb {\n  a: 2\n}\nc: 3\n')
        self.assertEqual(fields, {"a": "x:1", "c": "3"})


def main():
    global REPO
    parser = argparse.ArgumentParser()
    parser.add_argument("--source", required=True)
    args, rest = parser.parse_known_args()
    REPO = Repo(os.path.abspath(args.source))
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)


if __name__ == "__main__":
    main()
