"""`pip install --no-deps --no-build-isolation ./python` with Debian's
Python packages only (a venv seeing the system site-packages, no index):
the installed package carries stubs generated at build time and talks to
the server. Built from a copy of python/ and proto/, so the source tree
gets no build folders."""
import os
import shutil
import subprocess
import sys


def test_pip_install_generates_the_stubs_and_the_package_works(request, server, tmp_path):
    source = request.config.getoption("--source")
    for folder in ("python", "proto"):
        shutil.copytree(os.path.join(source, folder), tmp_path / folder,
                        ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__"))
    assert not (tmp_path / "python" / "vte_client" / "_proto").exists()
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)],
                   check=True, capture_output=True)
    python = str(venv / "bin" / "python")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PIP_INDEX_URL")}
    pip = subprocess.run([python, "-m", "pip", "install", "--no-deps", "--no-build-isolation",
                          "--no-index", "./python"],
                         cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert pip.returncode == 0, pip.stdout + pip.stderr
    probe = subprocess.run([python, "-c", (
        "import numpy as np, vte_client, vte_client._proto as p\n"
        "c = vte_client.Client(%r)\n"
        "e = c.embed('hopper', np.zeros((5, 11)), np.zeros((5, 3)))\n"
        "print(p.__file__); print(e.version, e.mean.shape)\n") % server.target],
        cwd=str(tmp_path / "venv"), env=env, capture_output=True, text=True, timeout=120)
    assert probe.returncode == 0, probe.stderr
    stubs, answer = probe.stdout.splitlines()
    assert stubs.startswith(str(venv)) and "site-packages" in stubs
    assert answer == "2 (4,)"
