"""Child processes for the deploy tests: every process started here gets
SIGKILL if the test process dies (PR_SET_PDEATHSIG), and stop_all() ends
the rest (SIGTERM, then SIGKILL), so nothing outlives a failing or
timed-out test."""
import ctypes
import os
import signal
import socket
import subprocess
import time
import urllib.error
import urllib.request

_PR_SET_PDEATHSIG = 1
_libc = ctypes.CDLL("libc.so.6", use_errno=True)


def _die_with_parent():
    _libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)


class Processes:
    def __init__(self, log_dir):
        self.log_dir = log_dir
        self.started = []  # (name, Popen, log path)

    def start(self, name, argv, **kwargs):
        log = os.path.join(self.log_dir, name + ".log")
        with open(log, "wb") as out:
            p = subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT,
                                 stdin=subprocess.DEVNULL,
                                 preexec_fn=_die_with_parent, **kwargs)
        self.started.append((name, p, log))
        return p

    def log(self, name):
        for n, _, path in self.started:
            if n == name:
                with open(path, errors="replace") as f:
                    return f.read()
        return ""

    def stop(self, p, timeout=20.0):
        """SIGTERM, then SIGKILL after `timeout`; the exit code (negative:
        the signal that ended it)."""
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
            try:
                p.wait(timeout)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        return p.returncode

    def stop_all(self):
        for _, p, _ in reversed(self.started):
            self.stop(p, timeout=10.0)

    def logs(self):
        return "\n".join("----- %s (%s) -----\n%s" % (n, " ".join(p.args), self.log(n))
                         for n, p, _ in self.started)


def run(argv, timeout=120.0, **kwargs):
    """Runs to completion; CompletedProcess with text stdout/stderr."""
    return subprocess.run(argv, capture_output=True, text=True, timeout=timeout,
                          stdin=subprocess.DEVNULL, preexec_fn=_die_with_parent, **kwargs)


def free_port():
    """A loopback port nobody listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(what, predicate, timeout, alive=None, interval=0.2):
    """Polls predicate() until it returns something truthy (returned), or
    raises with `what` after `timeout` s or when alive() turns False."""
    until = time.monotonic() + timeout
    last_error = None
    while time.monotonic() < until:
        try:
            value = predicate()
            if value:
                return value
        except Exception as e:  # noqa: BLE001 - retried until the deadline
            last_error = e
        if alive is not None and not alive():
            raise RuntimeError("%s: the process exited (%s)" % (what, last_error))
        time.sleep(interval)
    raise TimeoutError("%s: not within %.0f s (last error: %s)" % (what, timeout, last_error))


def http_get(url, timeout=5.0):
    try:
        with urllib.request.urlopen(url, timeout=timeout) as r:
            return r.status, r.read().decode()
    except urllib.error.HTTPError as e:
        return e.code, e.read().decode(errors="replace")


def read_port_file(path):
    """{"grpc_port": N, "metrics_port": M} once vte-server wrote it."""
    if not os.path.exists(path):
        return None
    ports = {}
    with open(path) as f:
        for line in f:
            k, _, v = line.strip().partition("=")
            if v.isdigit():
                ports[k] = int(v)
    return ports if {"grpc_port", "metrics_port"} <= set(ports) else None
