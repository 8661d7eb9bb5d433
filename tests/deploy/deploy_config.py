"""Reads the deployment files of the repository for the deploy tests:
deploy/server.pbtxt, the Dockerfile, the compose file, the Kubernetes
manifests (their pod templates and label selectors) and the names the C++
code defines (health service, metrics)."""
import os
import re
import shlex

import yaml


def text_proto_fields(text):
    """Top-level scalar fields of a text-format message: {name: value}
    (strings unquoted); nested messages are skipped."""
    fields, depth = {}, 0
    for raw in text.splitlines():
        line = re.sub(r"#.*", "", raw).strip()
        if not line:
            continue
        if depth == 0:
            m = re.match(r'^(\w+)\s*:\s*("(?:[^"\\]|\\.)*"|[^\s{]+)$', line)
            if m:
                value = m.group(2)
                fields[m.group(1)] = value[1:-1] if value.startswith('"') else value
        depth += line.count("{") - line.count("}")
    return fields


def port_of(address):
    host, _, port = address.rpartition(":")
    if not host or not port.isdigit():
        raise ValueError("not host:port: %r" % address)
    return int(port)


def flag_value(argv, flag):
    """The value of --flag in an argument list (--flag v or --flag=v)."""
    for i, a in enumerate(argv):
        if a == flag and i + 1 < len(argv):
            return argv[i + 1]
        if a.startswith(flag + "="):
            return a[len(flag) + 1:]
    return None


class Dockerfile:
    """Instructions per stage: [(INSTRUCTION, arguments text)]."""

    def __init__(self, text):
        joined = re.sub(r"\\\n", " ", text)
        self.stages = []
        for raw in joined.splitlines():
            line = raw.strip()
            if not line or line.startswith("#"):
                continue
            word, _, rest = line.partition(" ")
            word = word.upper()
            if word == "FROM":
                parts = rest.split()
                name = parts[2] if len(parts) >= 3 and parts[1].upper() == "AS" else None
                self.stages.append({"from": parts[0], "name": name, "ins": []})
            elif self.stages:
                self.stages[-1]["ins"].append((word, rest.strip()))

    def stage(self, name):
        for s in self.stages:
            if s["name"] == name:
                return s
        raise KeyError("no stage %r" % name)

    @staticmethod
    def all(stage, word):
        return [rest for w, rest in stage["ins"] if w == word]

    @staticmethod
    def exec_form(rest):
        """A JSON-array (exec form) argument list, or the shell words."""
        rest = rest.strip()
        if rest.startswith("["):
            return yaml.safe_load(rest)
        return shlex.split(rest)


class Repo:
    def __init__(self, source):
        self.source = source

    def path(self, rel):
        return os.path.join(self.source, rel)

    def read(self, rel):
        with open(self.path(rel)) as f:
            return f.read()

    def yaml(self, rel):
        return yaml.safe_load(self.read(rel))

    def yaml_all(self, rel):
        return [d for d in yaml.safe_load_all(self.read(rel)) if d is not None]

    def server_config(self):
        return text_proto_fields(self.read("deploy/server.pbtxt"))

    def project_version(self):
        m = re.search(r"project\(vte VERSION ([0-9.]+)", self.read("CMakeLists.txt"))
        return m.group(1)

    def image(self):
        return "vte:" + self.project_version()

    def health_service_name(self):
        m = re.search(r'kVteServiceName\[\]\s*=\s*"([^"]+)"',
                      self.read("vte/serving/server.h"))
        return m.group(1)

    def metric_names(self):
        """{name: type} of the metrics vte/serving/metrics.cc registers."""
        text = self.read("vte/serving/metrics.cc")
        out = {}
        for m in re.finditer(r"Build(Counter|Gauge|Histogram)\(\)\s*\.Name\(\"(\w+)\"\)", text):
            out[m.group(2)] = m.group(1).lower()
        return out

    def model_names(self):
        return re.findall(r'name:\s*"([^"]+)"',
                          re.sub(r"#.*", "", self.read("models/models.pbtxt")))

    def dockerfile(self):
        return Dockerfile(self.read("Dockerfile"))


def pod_templates(doc):
    """[(field path, pod template)] of a Kubernetes manifest: the template of
    a workload (Deployment, StatefulSet, DaemonSet, ReplicaSet, Job), of a
    CronJob's Job, or a bare Pod; [] for other kinds."""
    kind, spec = doc["kind"], doc.get("spec", {})
    if kind == "Pod":
        return [("", doc)]
    if kind == "CronJob":
        return [("spec.jobTemplate.spec.template", spec["jobTemplate"]["spec"]["template"])]
    if "template" in spec and "spec" in spec["template"]:
        return [("spec.template", spec["template"])]
    return []


def selector_matches(selector, labels):
    """Whether a Kubernetes label selector (matchLabels, matchExpressions)
    selects an object with these labels; the empty selector selects all."""
    labels = labels or {}
    for k, v in (selector.get("matchLabels") or {}).items():
        if labels.get(k) != v:
            return False
    for e in selector.get("matchExpressions") or []:
        key, op, values = e["key"], e["operator"], e.get("values", [])
        if op == "In" and labels.get(key) not in values:
            return False
        if op == "NotIn" and labels.get(key) in values:
            return False
        if op == "Exists" and key not in labels:
            return False
        if op == "DoesNotExist" and key in labels:
            return False
    return True
