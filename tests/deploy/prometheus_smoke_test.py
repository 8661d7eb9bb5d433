#!/usr/bin/python3
"""Deploy smoke test: the real Prometheus (Debian's `prometheus`) runs with
the project's deploy/prometheus/prometheus.yml, only its targets rewritten
to the loopback metrics port of a real vte-server serving a tiny untrained
bundle; Prometheus's HTTP API must report the target up, and the request
counter it scraped must rise to the server's own count after vte-client
traffic. Free ports, a temporary folder, every process stopped at the end.
  prometheus_smoke_test.py --source DIR --server BIN --client BIN
                           --trainer BIN [--prometheus BIN]
Exit 77 (CTest's skip code) when Prometheus is not installed."""
import argparse
import copy
import json
import os
import shutil
import sys
import tempfile
import unittest
import urllib.parse

import yaml

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from processes import Processes, free_port, http_get, read_port_file, run, wait_for  # noqa: E402

ARGS = None


def rewrite_targets(config, target):
    """A copy of a Prometheus config with every static target replaced by
    `target`, nothing else changed."""
    out = copy.deepcopy(config)
    for job in out["scrape_configs"]:
        for sc in job.get("static_configs", []):
            sc["targets"] = [target for _ in sc["targets"]]
    return out


def sum_requests(metrics_text):
    """Sum of vte_requests_total over its label sets, from /metrics text."""
    total = 0.0
    for line in metrics_text.splitlines():
        if line.startswith("vte_requests_total{") or line.startswith("vte_requests_total "):
            total += float(line.rsplit(" ", 1)[1])
    return total


class PrometheusScrapesServerTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.mkdtemp(prefix="vte_prometheus_smoke_")
        cls.procs = Processes(cls.dir)
        cls.addClassCleanup(cls.cleanup)
        # a tiny real bundle in a repository of its own
        repo = os.path.join(cls.dir, "models")
        made = run([ARGS.trainer, "untrained-bundle", "--env", "hopper", "--out", repo,
                    "--version", "1"])
        assert made.returncode == 0, made.stderr
        with open(os.path.join(repo, "models.pbtxt"), "w") as f:
            f.write('models { name: "hopper" }\n')

        port_file = os.path.join(cls.dir, "ports")
        cls.server = cls.procs.start("vte-server", [
            ARGS.server, "--config", os.path.join(ARGS.source, "deploy/server.pbtxt"),
            "--model_repository", repo, "--listen_address", "127.0.0.1:0",
            "--metrics_address", "127.0.0.1:0", "--admin_address", "127.0.0.1:0",
            "--port_file", port_file])
        ports = wait_for("vte-server ports", lambda: read_port_file(port_file), 120,
                         alive=lambda: cls.server.poll() is None)
        cls.grpc = "127.0.0.1:%d" % ports["grpc_port"]
        cls.metrics_port = ports["metrics_port"]

        with open(os.path.join(ARGS.source, "deploy/prometheus/prometheus.yml")) as f:
            cls.project_config = yaml.safe_load(f)
        cls.config = rewrite_targets(cls.project_config, "127.0.0.1:%d" % cls.metrics_port)
        config_path = os.path.join(cls.dir, "prometheus.yml")
        with open(config_path, "w") as f:
            yaml.safe_dump(cls.config, f)
        # a free port can be taken between the probe and the bind: retry
        for attempt in range(3):
            cls.prom_port = free_port()
            cls.prometheus = cls.procs.start("prometheus-%d" % attempt, [
                ARGS.prometheus, "--config.file=" + config_path,
                "--storage.tsdb.path=" + os.path.join(cls.dir, "tsdb-%d" % attempt),
                "--web.listen-address=127.0.0.1:%d" % cls.prom_port])
            try:
                wait_for("Prometheus ready", lambda: http_get(cls.api("/-/ready"))[0] == 200,
                         60, alive=lambda: cls.prometheus.poll() is None)
                break
            except RuntimeError:
                if "address already in use" not in cls.procs.log("prometheus-%d" % attempt):
                    raise
        cls.job = cls.project_config["scrape_configs"][0]["job_name"]

    @classmethod
    def cleanup(cls):
        cls.procs.stop_all()
        # (CTest shows it only when the test fails)
        print(cls.procs.logs(), file=sys.stderr)
        shutil.rmtree(cls.dir, ignore_errors=True)

    @classmethod
    def api(cls, path, **query):
        url = "http://127.0.0.1:%d%s" % (cls.prom_port, path)
        return url + ("?" + urllib.parse.urlencode(query) if query else "")

    def query(self, expr):
        """The value of an instant query returning one sample, or None."""
        status, body = http_get(self.api("/api/v1/query", query=expr))
        self.assertEqual(status, 200, body)
        data = json.loads(body)
        self.assertEqual(data["status"], "success", body)
        result = data["data"]["result"]
        return float(result[0]["value"][1]) if result else None

    def target(self):
        status, body = http_get(self.api("/api/v1/targets", state="active"))
        self.assertEqual(status, 200, body)
        (t,) = json.loads(body)["data"]["activeTargets"]
        return t

    def test_only_the_targets_were_rewritten(self):
        original = copy.deepcopy(self.project_config)
        rewritten = copy.deepcopy(self.config)
        for cfg in (original, rewritten):
            for job in cfg["scrape_configs"]:
                for sc in job.get("static_configs", []):
                    sc.pop("targets")
        self.assertEqual(original, rewritten)

    def test_target_up_and_request_counter_rises_after_traffic(self):
        t = wait_for("target up", lambda: (lambda t: t if t["health"] == "up" else None)(self.target()),
                     60)
        self.assertEqual(t["labels"]["job"], self.job)
        self.assertEqual(t["scrapeUrl"], "http://127.0.0.1:%d/metrics" % self.metrics_port)
        self.assertEqual(wait_for("up == 1", lambda: self.query('up{job="%s"}' % self.job), 30), 1.0)
        self.assertEqual(wait_for("a model serving", lambda: self.query(
            'vte_model_versions_loaded{job="%s", model="hopper"}' % self.job), 30), 1.0)
        before = self.query('sum(vte_requests_total{job="%s"})' % self.job) or 0.0

        # traffic through the client program: metadata, Act and Embed calls
        for argv in (["models"],
                     ["bench", "--model", "hopper", "--rpc", "act", "--duration", "1",
                      "--warmup", "0", "--concurrency", "2"],
                     ["bench", "--model", "hopper", "--rpc", "embed", "--steps", "50",
                      "--duration", "0.5", "--warmup", "0"]):
            r = run([ARGS.client, argv[0], "--server", self.grpc] + argv[1:])
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)

        status, text = http_get("http://127.0.0.1:%d/metrics" % self.metrics_port)
        self.assertEqual(status, 200)
        served = sum_requests(text)
        self.assertGreater(served, before + 10)
        # Prometheus catches up with the server's count at its next scrapes
        expr = 'sum(vte_requests_total{job="%s"})' % self.job
        scraped = wait_for("scraped request count %g" % served,
                           lambda: (lambda v: v if v == served else None)(self.query(expr)), 60)
        self.assertGreater(scraped, before)
        act = self.query('sum(vte_requests_total{job="%s", method="Act", code="OK"})' % self.job)
        self.assertGreater(act, 0)
        embed = self.query('sum(vte_requests_total{job="%s", method="Embed", code="OK"})' % self.job)
        self.assertGreater(embed, 0)


def main():
    global ARGS
    parser = argparse.ArgumentParser()
    parser.add_argument("--source", required=True)
    parser.add_argument("--server", required=True)
    parser.add_argument("--client", required=True)
    parser.add_argument("--trainer", required=True)
    parser.add_argument("--prometheus", default=shutil.which("prometheus") or "/usr/bin/prometheus")
    ARGS, rest = parser.parse_known_args()
    if not os.access(ARGS.prometheus, os.X_OK):
        print("SKIP: no Prometheus server at %s (Debian package `prometheus`, "
              "see scripts/install-deps.sh)" % ARGS.prometheus)
        sys.exit(77)
    prog = unittest.main(argv=[sys.argv[0]] + rest, verbosity=2, exit=False)
    sys.exit(0 if prog.result.wasSuccessful() else 1)


if __name__ == "__main__":
    main()
