#!/usr/bin/python3
"""The Dockerfile, deploy/docker-compose.yml, the Prometheus config, the
Kubernetes manifests and the Grafana dashboard agree with the server config
(deploy/server.pbtxt) and with the code: ports, the health service name,
the config path, the model repository path, the image name, the metric
names. The Kubernetes pods are hardened (non-root, read-only root, no
privileges, RuntimeDefault seccomp), the server mounts its TLS Secret, a
NetworkPolicy and a PodDisruptionBudget cover the server pods.
  manifests_test.py --source <repository root>"""
import argparse
import fnmatch
import json
import os
import posixpath
import re
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from deploy_config import (Dockerfile, Repo, flag_value, pod_templates, port_of,  # noqa: E402
                           selector_matches, text_proto_fields)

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
        cls.k8s_files = {}
        for name in os.listdir(REPO.path("deploy/k8s")):
            if name.endswith(".yaml") and name != "kustomization.yaml":
                for doc in REPO.yaml_all("deploy/k8s/" + name):
                    cls.k8s[(doc["kind"], doc["metadata"]["name"])] = doc
                    cls.k8s_files[(doc["kind"], doc["metadata"]["name"])] = name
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

    def test_build_stage_copies_every_folder_the_build_reads(self):
        # what the top-level CMakeLists.txt includes and adds, and what the
        # build script runs: a missing COPY fails at configure, inside the image
        build = self.docker.stage("build")
        copied = {c.split()[0].rstrip("/") for c in Dockerfile.all(build, "COPY")}
        top = REPO.read("CMakeLists.txt")
        needed = set(re.findall(r"^\s*include\((cmake)/", top, re.M))
        needed |= set(re.findall(r"^\s*add_subdirectory\((\w+)", top, re.M))
        self.assertIn("vte", needed)
        self.assertIn("cmake", needed)
        for folder in sorted(needed):
            self.assertIn(folder, copied, "the build stage must COPY %s/" % folder)
        self.assertIn("CMakeLists.txt", copied)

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
        sources = ["CMakeLists.txt", "cmake", "proto", "vte", "trainer", "server", "client",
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

    def test_dockerignore_keeps_baselines_and_milestones_out(self):
        rules = [l.strip().rstrip("/") for l in REPO.read(".dockerignore").splitlines()
                 if l.strip() and not l.startswith("#")]

        def excluded(path):  # the last matching rule decides, as for docker
            out = False
            for rule in rules:
                pattern = rule.lstrip("!")
                if fnmatch.fnmatchcase(path, pattern) or path.startswith(pattern + "/"):
                    out = not rule.startswith("!")
            return out

        for path in ["artifacts/baselines/hopper-vte-mlp", "artifacts/milestones/sac",
                     "artifacts/milestones/iq", "artifacts/milestones/pipeline"]:
            self.assertTrue(excluded(path), path + " would be sent into the image")
        for path in ["models/hopper", "models/models.pbtxt", "artifacts/level-policies/hopper"]:
            self.assertFalse(excluded(path), path + " is missing from the image")
        # every served name, and nothing else under models/
        served = re.findall(r'^models \{ name: "([^"]+)"', REPO.read("models/models.pbtxt"),
                            re.M)
        self.assertGreater(len(served), 0)
        for name in served:
            self.assertFalse(excluded("models/" + name), name + " is served but not in the image")
        self.assertTrue(excluded("models/not-served"), "unserved models would enter the image")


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

    def test_indexed_training_job(self):
        """deploy/k8s/train-job.yaml: rank = completion index, pod 0's stable
        name as MASTER_ADDR through a headless Service, shared storage."""
        job = self.k8s[("Job", "vte-train-hopper")]
        spec = job["spec"]
        self.assertEqual(spec["completionMode"], "Indexed")
        self.assertEqual(spec["parallelism"], spec["completions"],
                         "every rank must run at once: the rendezvous waits for all")
        pod = spec["template"]["spec"]
        (c,) = pod["containers"]
        self.assertEqual(c["image"], self.image)
        self.assertEqual(c["command"], ["vte-trainer"])
        self.assertIn("--resume", c["args"])
        env = {e["name"]: e for e in c["env"]}
        self.assertEqual(env["RANK"]["valueFrom"]["fieldRef"]["fieldPath"],
                         "metadata.annotations['batch.kubernetes.io/job-completion-index']")
        self.assertEqual(int(env["WORLD_SIZE"]["value"]), spec["completions"])
        service = self.k8s[("Service", pod["subdomain"])]
        self.assertEqual(service["spec"]["clusterIP"], "None")
        self.assertTrue(selector_matches(service["spec"]["selector"],
                                         spec["template"]["metadata"]["labels"]))
        self.assertEqual(env["MASTER_ADDR"]["value"],
                         "%s-0.%s" % (job["metadata"]["name"], pod["subdomain"]))
        port = int(env["MASTER_PORT"]["value"])
        self.assertIn(port, [p["port"] for p in service["spec"]["ports"]])
        self.assertIn(port, [p["containerPort"] for p in c["ports"]])
        self.assertEqual(env["OPENBLAS_NUM_THREADS"]["value"], "1")
        mounts = [m["mountPath"].rstrip("/") + "/" for m in c["volumeMounts"]
                  if not m.get("readOnly")]
        for flag in ("--dataset", "--out", "--love"):
            self.assertTrue(any(flag_value(c["args"], flag).startswith(m) for m in mounts), flag)
        self.assertTrue(os.path.isfile(REPO.path(flag_value(c["args"], "--config"))))
        for v in pod["volumes"]:
            pvc = self.k8s[("PersistentVolumeClaim", v["persistentVolumeClaim"]["claimName"])]
            self.assertIn("ReadWriteMany", pvc["spec"]["accessModes"])

    def test_kustomization_lists_existing_files(self):
        k = REPO.yaml("deploy/k8s/kustomization.yaml")
        for r in k["resources"]:
            self.assertTrue(os.path.isfile(REPO.path("deploy/k8s/" + r)), r)
        kinds = {d["kind"] for r in k["resources"] for d in REPO.yaml_all("deploy/k8s/" + r)}
        self.assertEqual(kinds, {"ConfigMap", "Deployment", "Service", "HorizontalPodAutoscaler",
                                 "NetworkPolicy", "PodDisruptionBudget"})


class KubernetesManifestTest(DeployTest):
    """Helpers naming a manifest's field in failure messages."""

    def where(self, key, field):
        return "deploy/k8s/%s (%s %s): %s" % (self.k8s_files[key], key[0], key[1], field)

    def pods(self):
        """[(manifest key, field path of the pod spec, pod template)] of every
        manifest that makes pods."""
        out = []
        for key in sorted(self.k8s):
            for path, template in pod_templates(self.k8s[key]):
                out.append((key, (path + "." if path else "") + "spec", template))
        return out

    @staticmethod
    def containers(pod_spec, path):
        """[(field path, container)], init containers included."""
        return [("%s.%s[%s]" % (path, field, c["name"]), c)
                for field in ("initContainers", "containers") for c in pod_spec.get(field) or []]

    def of_kind(self, kind):
        return [(k, d) for k, d in sorted(self.k8s.items()) if k[0] == kind]

    def server_labels(self):
        return self.deployment()["spec"]["template"]["metadata"]["labels"]

    def container_port(self, port):
        """A container port number of the server from a number or a port name."""
        if isinstance(port, int):
            return port
        return {p["name"]: p["containerPort"] for p in self.server_container()["ports"]}[port]

    def one_selecting_the_server(self, kind, selector_of):
        found = [(k, d) for k, d in self.of_kind(kind)
                 if selector_matches(selector_of(d), self.server_labels())]
        self.assertEqual(len(found), 1, "deploy/k8s: one %s selects the vte-server pods, found %s"
                         % (kind, [k[1] for k, _ in found]))
        return found[0]

    def assert_selects_only_the_server(self, key, field, selector):
        self.assertTrue(selector_matches(selector, self.server_labels()),
                        self.where(key, field + " must select the vte-server pods"))
        for other, _, template in self.pods():
            if other != ("Deployment", "vte-server"):
                self.assertFalse(selector_matches(selector, template["metadata"].get("labels")),
                                 self.where(key, field + " also selects the pods of %s %s" % other))


class KubernetesPodSecurityTest(KubernetesManifestTest):
    def image_user(self):
        uid, _, gid = Dockerfile.all(self.runtime, "USER")[-1].partition(":")
        return int(uid), int(gid) if gid else None

    def test_server_and_job_pods_are_checked(self):
        keys = {key for key, _, _ in self.pods()}
        self.assertIn(("Deployment", "vte-server"), keys)
        self.assertIn(("Job", "vte-embed-hopper"), keys)
        self.assertIn(("Job", "vte-train-hopper"), keys)

    def test_pods_run_as_the_non_root_image_user(self):
        uid, gid = self.image_user()
        for key, path, template in self.pods():
            sc = template["spec"].get("securityContext") or {}
            field = path + ".securityContext."
            self.assertIs(sc.get("runAsNonRoot"), True, self.where(key, field + "runAsNonRoot must be true"))
            for name, want in (("runAsUser", uid), ("runAsGroup", gid), ("fsGroup", gid)):
                value = sc.get(name)
                self.assertTrue(isinstance(value, int) and not isinstance(value, bool) and value != 0,
                                self.where(key, field + "%s must be a non-zero number, is %r"
                                           % (name, value)))
                if want is not None:
                    self.assertEqual(value, want, self.where(
                        key, field + "%s must be the Dockerfile's USER (%d)" % (name, want)))
            for cpath, c in self.containers(template["spec"], path):
                csc = c.get("securityContext") or {}
                self.assertIsNot(csc.get("runAsNonRoot"), False,
                                 self.where(key, cpath + ".securityContext.runAsNonRoot must not be false"))
                for name in ("runAsUser", "runAsGroup"):
                    self.assertNotEqual(csc.get(name), 0,
                                        self.where(key, cpath + ".securityContext.%s must not be 0" % name))

    def test_root_filesystems_are_read_only(self):
        for key, path, template in self.pods():
            for cpath, c in self.containers(template["spec"], path):
                self.assertIs((c.get("securityContext") or {}).get("readOnlyRootFilesystem"), True,
                              self.where(key, cpath + ".securityContext.readOnlyRootFilesystem must be true"))

    def test_containers_cannot_gain_privileges(self):
        for key, path, template in self.pods():
            for host in ("hostNetwork", "hostPID", "hostIPC"):
                self.assertIsNot(template["spec"].get(host), True,
                                 self.where(key, "%s.%s must not be true" % (path, host)))
            for cpath, c in self.containers(template["spec"], path):
                csc = c.get("securityContext") or {}
                field = cpath + ".securityContext."
                self.assertIs(csc.get("allowPrivilegeEscalation"), False,
                              self.where(key, field + "allowPrivilegeEscalation must be false"))
                self.assertIsNot(csc.get("privileged"), True,
                                 self.where(key, field + "privileged must not be true"))
                caps = csc.get("capabilities") or {}
                self.assertIn("ALL", caps.get("drop") or [],
                              self.where(key, field + "capabilities.drop must hold ALL"))
                self.assertFalse(caps.get("add"), self.where(key, field + "capabilities.add must be empty"))

    def test_seccomp_profile_is_the_runtime_default(self):
        for key, path, template in self.pods():
            pod_profile = ((template["spec"].get("securityContext") or {}).get("seccompProfile") or {})
            for cpath, c in self.containers(template["spec"], path):
                profile = (c.get("securityContext") or {}).get("seccompProfile") or pod_profile
                self.assertEqual(profile.get("type"), "RuntimeDefault", self.where(
                    key, "%s.securityContext.seccompProfile.type (or the pod's) must be RuntimeDefault"
                    % cpath))

    def test_server_writes_only_to_an_empty_dir_at_tmp(self):
        key = ("Deployment", "vte-server")
        volumes = {v["name"]: v for v in self.deployment()["spec"]["template"]["spec"]["volumes"]}
        writable = {m["mountPath"].rstrip("/"): m["name"] for m in self.server_container()["volumeMounts"]
                    if not m.get("readOnly")}
        self.assertIn("/tmp", writable, self.where(
            key, "spec.template.spec.containers[vte-server].volumeMounts must mount /tmp writable"))
        for path, name in writable.items():
            self.assertIn("emptyDir", volumes[name], self.where(
                key, "spec.template.spec.volumes[%s] (writable at %s) must be an emptyDir" % (name, path)))

    def test_embedding_job_writes_to_its_volume(self):
        key = ("Job", "vte-embed-hopper")
        (c,) = self.k8s[key]["spec"]["template"]["spec"]["containers"]
        out = flag_value(c["args"], "--out")
        writable = [m["mountPath"].rstrip("/") + "/" for m in c["volumeMounts"] if not m.get("readOnly")]
        self.assertTrue(any(out.startswith(m) for m in writable), self.where(
            key, "spec.template.spec.containers[%s].volumeMounts: --out %s is on no writable mount"
            % (c["name"], out)))


class KubernetesTlsSecretTest(KubernetesManifestTest):
    TLS_DIR = "/etc/vte/tls"

    def test_secret_is_mounted_read_only_and_optional(self):
        key = ("Deployment", "vte-server")
        pod_path = "spec.template.spec"
        volumes = [v for v in self.deployment()["spec"]["template"]["spec"]["volumes"]
                   if (v.get("secret") or {}).get("secretName") == "vte-tls"]
        self.assertEqual(len(volumes), 1,
                         self.where(key, pod_path + ".volumes: one Secret volume of vte-tls"))
        name, secret = volumes[0]["name"], volumes[0]["secret"]
        field = "%s.volumes[%s].secret." % (pod_path, name)
        self.assertIs(secret.get("optional"), True, self.where(
            key, field + "optional must be true (pods start without the Secret)"))
        self.assertEqual(secret.get("defaultMode", 0o644) & 0o007, 0, self.where(
            key, field + "defaultMode must not be world-readable"))
        mounts = [m for m in self.server_container()["volumeMounts"] if m["name"] == name]
        field = "%s.containers[vte-server].volumeMounts[%s]." % (pod_path, name)
        self.assertEqual([m["mountPath"].rstrip("/") for m in mounts], [self.TLS_DIR],
                         self.where(key, field + "mountPath must be " + self.TLS_DIR))
        self.assertIs(mounts[0].get("readOnly"), True, self.where(key, field + "readOnly must be true"))
        # a subPath mount would not see a renewed certificate
        self.assertNotIn("subPath", mounts[0], self.where(key, field + "subPath must not be set"))

    def test_readme_names_the_files_the_tls_block_reads(self):
        readme = REPO.read("deploy/README.md")
        for f in ("tls.crt", "tls.key", "ca.crt"):
            path = posixpath.join(self.TLS_DIR, f)
            self.assertTrue(path in readme, "deploy/README.md must name " + path)


class KubernetesMutualTlsOverlayTest(DeployTest):
    """deploy/k8s/mtls: the base stack, its config with the tls block
    enabled and nothing else changed, and exec probes on the admin listener."""
    DIR = "deploy/k8s/mtls"
    TLS_DIR = KubernetesTlsSecretTest.TLS_DIR

    def test_overlay_builds_on_the_base_stack(self):
        k = REPO.yaml(self.DIR + "/kustomization.yaml")
        self.assertEqual([r.rstrip("/") for r in k["resources"]], [".."])
        (gen,) = k["configMapGenerator"]
        self.assertEqual(gen["name"], "vte-server-config")
        self.assertEqual(gen["behavior"], "replace")
        self.assertEqual(gen["files"], ["server.pbtxt"])
        self.assertTrue(k["generatorOptions"]["disableNameSuffixHash"],
                        "the Deployment names the ConfigMap without a hash suffix")
        for patch in k["patches"]:
            self.assertTrue(os.path.isfile(REPO.path(posixpath.join(self.DIR, patch["path"]))))

    def test_config_differs_from_the_base_only_by_mutual_tls(self):
        text = REPO.read(self.DIR + "/server.pbtxt")
        self.assertEqual(text_proto_fields(text), self.config)
        block = re.search(r"^tls\s*\{([^}]*)\}", re.sub(r"#.*", "", text), re.M)
        self.assertIsNotNone(block, "server.pbtxt must set the tls block")
        tls = dict(re.findall(r'(\w+)\s*:\s*"?([^"\s]+)"?', block.group(1)))
        self.assertEqual(tls, {"cert_file": self.TLS_DIR + "/tls.crt",
                               "key_file": self.TLS_DIR + "/tls.key",
                               "client_ca_file": self.TLS_DIR + "/ca.crt",
                               "require_client_cert": "true"})
        # and the base config leaves it commented out (plaintext by default)
        self.assertIsNone(re.search(r"^tls\s*\{", re.sub(r"#.*", "", REPO.read(
            "deploy/server.pbtxt")), re.M))

    def test_probes_ask_the_admin_listener_with_vte_client(self):
        admin = self.config["admin_address"]
        self.assertTrue(admin.startswith("127.0.0.1:"), "the admin listener stays pod-local")
        (patch,) = [d for d in REPO.yaml_all(self.DIR + "/exec-probes.yaml")
                    if d["kind"] == "Deployment"]
        self.assertEqual(patch["metadata"]["name"], "vte-server")
        (c,) = patch["spec"]["template"]["spec"]["containers"]
        self.assertEqual(c["name"], "vte-server")
        service = REPO.health_service_name()
        for probe in ("startupProbe", "readinessProbe", "livenessProbe"):
            self.assertIn("grpc", c[probe], probe + ": grpc: null removes the gRPC probe")
            self.assertIsNone(c[probe]["grpc"])
            argv = c[probe]["exec"]["command"]
            self.assertEqual(argv[:2], ["vte-client", "health"])
            self.assertEqual(flag_value(argv, "--server"), admin)
            self.assertLess(float(flag_value(argv, "--timeout")), c[probe]["timeoutSeconds"]
                            if "timeoutSeconds" in c[probe] else
                            self.server_container()[probe].get("timeoutSeconds", 1))
        self.assertEqual(flag_value(c["readinessProbe"]["exec"]["command"], "--service"), service)


class KubernetesNetworkPolicyTest(KubernetesManifestTest):
    CLIENT_LABEL = {"vte-client": "true"}

    def policy(self):
        return self.one_selecting_the_server("NetworkPolicy", lambda d: d["spec"]["podSelector"])

    def ingress_by_port(self):
        """{container port: the rule's peers} of the server's NetworkPolicy."""
        key, policy = self.policy()
        rules = {}
        for i, rule in enumerate(policy["spec"].get("ingress") or []):
            field = "spec.ingress[%d]." % i
            # an absent or empty list admits every peer or every port
            self.assertTrue(rule.get("from"), self.where(key, field + "from must list the peers"))
            self.assertTrue(rule.get("ports"), self.where(key, field + "ports must list the ports"))
            for j, p in enumerate(rule["ports"]):
                self.assertEqual(p.get("protocol", "TCP"), "TCP",
                                 self.where(key, field + "ports[%d].protocol" % j))
                port = self.container_port(p["port"])
                self.assertNotIn(port, rules, self.where(key, field + "ports: %d in two rules" % port))
                rules[port] = rule["from"]
        return key, rules

    def peers_of(self, port):
        key, rules = self.ingress_by_port()
        self.assertIn(port, rules, self.where(key, "spec.ingress has no rule for port %d" % port))
        return key, rules[port]

    def test_selects_only_the_server_pods_for_ingress(self):
        key, policy = self.policy()
        self.assert_selects_only_the_server(key, "spec.podSelector", policy["spec"]["podSelector"])
        self.assertIn("Ingress", policy["spec"].get("policyTypes", []),
                      self.where(key, "spec.policyTypes must hold Ingress"))

    def test_ports_are_the_service_and_container_ports(self):
        key, rules = self.ingress_by_port()
        self.assertEqual(set(rules), {self.grpc_port, self.metrics_port},
                         self.where(key, "spec.ingress[*].ports must be the gRPC and metrics ports"))
        service = {self.container_port(p["targetPort"])
                   for p in self.k8s[("Service", "vte-server")]["spec"]["ports"]}
        self.assertEqual(set(rules), service, self.where(key, "spec.ingress[*].ports must be service.yaml's"))

    def test_only_clients_reach_grpc(self):
        key, peers = self.peers_of(self.grpc_port)
        self.assertEqual(peers, [{"podSelector": {"matchLabels": self.CLIENT_LABEL}}],
                         self.where(key, "spec.ingress[port %d].from must be only the pods of the namespace "
                                    "labelled vte-client: \"true\"" % self.grpc_port))

    def test_pods_calling_the_server_carry_the_client_label(self):
        service = self.k8s[("Service", "vte-server")]["metadata"]["name"]
        callers = 0
        for key, path, template in self.pods():
            for cpath, c in self.containers(template["spec"], path):
                target = flag_value(c.get("args") or [], "--server") or ""
                if service in target and target.endswith(":%d" % self.grpc_port):
                    callers += 1
                    self.assertTrue(selector_matches({"matchLabels": self.CLIENT_LABEL},
                                                     template["metadata"].get("labels")),
                                    self.where(key, path.rsplit(".", 1)[0] + ".metadata.labels must hold "
                                               "vte-client: \"true\" (%s calls %s)" % (cpath, target)))
        self.assertGreater(callers, 0, "the embedding Job calls the server")

    def test_only_prometheus_reaches_metrics(self):
        key, peers = self.peers_of(self.metrics_port)
        field = "spec.ingress[port %d].from" % self.metrics_port
        # both selectors in one peer: Prometheus pods of that namespace, not either
        self.assertEqual(len(peers), 1, self.where(key, field + " must be one peer"))
        self.assertEqual(set(peers[0]), {"namespaceSelector", "podSelector"},
                         self.where(key, field + "[0] must hold a namespaceSelector and a podSelector"))
        readme = REPO.read("deploy/README.md")
        for selector in ("namespaceSelector", "podSelector"):
            labels = peers[0][selector].get("matchLabels")
            self.assertTrue(labels,
                            self.where(key, field + "[0].%s.matchLabels must not be empty" % selector))
            for k, v in labels.items():
                self.assertTrue("%s: %s" % (k, v) in readme,
                                "deploy/README.md must document the Prometheus label %s: %s" % (k, v))
        annotations = self.deployment()["spec"]["template"]["metadata"]["annotations"]
        self.assertEqual(annotations["prometheus.io/port"], str(self.metrics_port))


class KubernetesDisruptionBudgetTest(KubernetesManifestTest):
    def test_budget_selects_the_server_pods_and_lets_one_go(self):
        key, pdb = self.one_selecting_the_server("PodDisruptionBudget", lambda d: d["spec"]["selector"])
        spec = pdb["spec"]
        self.assert_selects_only_the_server(key, "spec.selector", spec["selector"])
        self.assertEqual(spec["selector"], self.deployment()["spec"]["selector"],
                         self.where(key, "spec.selector must be the Deployment's"))
        fields = [f for f in ("minAvailable", "maxUnavailable") if f in spec]
        self.assertEqual(len(fields), 1, self.where(key, "spec needs one of minAvailable, maxUnavailable"))
        field = fields[0]
        value = spec[field]
        self.assertIsInstance(value, int, self.where(key, "spec.%s must be a number of pods" % field))
        # the fewest pods there are: a drain evicts one and one keeps serving
        fewest = min(self.deployment()["spec"]["replicas"],
                     self.k8s[("HorizontalPodAutoscaler", "vte-server")]["spec"]["minReplicas"])
        self.assertTrue(1 <= value < fewest, self.where(
            key, "spec.%s must be at least 1 and below the %d replicas" % (field, fewest)))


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
