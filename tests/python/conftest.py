"""Fixtures of the Python SDK tests: a model repository of two tiny
untrained Hopper bundles (versions 1 and 2, both served), and three real
vte-server processes on loopback ports serving it: one with the default
limits and two with small limits that force the client to split calls
(few items and steps per call; few bytes per message).

Options (run_pytest.py passes them): --vte_server BIN --trainer BIN
--source DIR. Every process is stopped at the end, and killed if the test
process dies; the servers' logs are printed when a test failed.
"""
import os
import shutil
import sys
import tempfile

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, "deploy"))
from processes import Processes, http_get, read_port_file, run, wait_for  # noqa: E402

import vte_client  # noqa: E402

# name -> the `limits { }` of its config
SERVER_LIMITS = {
    "default": "",
    "few_items": "max_trajectories_per_call: 3 max_total_steps_per_call: 100 "
                 "max_states_per_call: 4",
    "few_bytes": "max_message_bytes: 8192",
}


def pytest_addoption(parser):
    parser.addoption("--vte_server", required=True, help="the vte-server binary")
    parser.addoption("--trainer", required=True,
                     help="the vte-trainer binary (its untrained-bundle command)")
    parser.addoption("--source", required=True, help="the repository root")


class Server:
    def __init__(self, name, target, metrics_port):
        self.name = name
        self.target = target
        self.metrics_port = metrics_port

    def requests(self, method):
        """vte_requests_total of `method`, summed over models and codes."""
        status, text = http_get("http://127.0.0.1:%d/metrics" % self.metrics_port)
        assert status == 200, text
        total = 0.0
        for line in text.splitlines():
            if line.startswith("vte_requests_total{") and 'method="%s"' % method in line:
                total += float(line.rsplit(" ", 1)[1])
        return int(total)


@pytest.fixture(scope="session")
def workdir():
    path = tempfile.mkdtemp(prefix="vte_python_sdk_")
    yield path
    shutil.rmtree(path, ignore_errors=True)


@pytest.fixture(scope="session")
def repository(request, workdir):
    repo = os.path.join(workdir, "models")
    trainer = request.config.getoption("--trainer")
    for version, seed in ((1, 1), (2, 2)):
        made = run([trainer, "untrained-bundle", "--env", "hopper", "--out", repo,
                    "--version", str(version), "--seed", str(seed)])
        assert made.returncode == 0, made.stdout + made.stderr
    with open(os.path.join(repo, "models.pbtxt"), "w") as f:
        f.write('models { name: "hopper" version_policy: "all" }\n')
    return repo


@pytest.fixture(scope="session")
def servers(request, workdir, repository):
    procs = Processes(workdir)
    binary = request.config.getoption("--vte_server")
    started = {}
    try:
        for name, limits in SERVER_LIMITS.items():
            config = os.path.join(workdir, name + ".pbtxt")
            with open(config, "w") as f:
                # (free ports for all three listeners: servers run side by side)
                f.write('listen_address: "127.0.0.1:0"\nmetrics_address: "127.0.0.1:0"\n'
                        'admin_address: "127.0.0.1:0"\n'
                        'model_repository: "%s"\nworker_threads: 1\n'
                        'limits { %s }\nstreaming { idle_timeout_seconds: 60 }\n'
                        % (repository, limits))
            port_file = os.path.join(workdir, name + ".ports")
            started[name] = (procs.start(name, [binary, "--config", config,
                                                "--port_file", port_file]), port_file)
        out = {}
        for name, (proc, port_file) in started.items():
            ports = wait_for("%s ports" % name, lambda: read_port_file(port_file), 120,
                             alive=lambda: proc.poll() is None)
            out[name] = Server(name, "127.0.0.1:%d" % ports["grpc_port"], ports["metrics_port"])
        yield out
    finally:
        procs.stop_all()
        if request.session.testsfailed:
            print(procs.logs(), file=sys.__stderr__)


@pytest.fixture(scope="session")
def server(servers):
    return servers["default"]


@pytest.fixture
def client(server):
    with vte_client.Client(server.target, timeout=60.0) as c:
        yield c
