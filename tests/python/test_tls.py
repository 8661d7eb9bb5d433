"""The SDK over TLS against a real vte-server with mutual TLS: a client with
a certificate from the server's CA is served (embed and act included), a
client without a certificate, one trusting another CA and a plaintext one
are refused with UnavailableError. Certificates are made here with the
openssl command (EC P-256, one day)."""
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, "deploy"))
from processes import Processes, read_port_file, wait_for  # noqa: E402

import vte_client  # noqa: E402
from trajectories import ACT_DIM, trajectory  # noqa: E402

pytestmark = pytest.mark.skipif(shutil.which("openssl") is None,
                                reason="needs the openssl command (Debian's openssl)")


def openssl(*args):
    subprocess.run(["openssl", *args], check=True, capture_output=True)


def make_ca(d, name):
    key, crt = os.path.join(d, name + ".key"), os.path.join(d, name + ".crt")
    openssl("req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:P-256", "-nodes",
            "-days", "1", "-subj", "/CN=" + name, "-keyout", key, "-out", crt)
    return crt, key


def issue(d, ca, name, alt="DNS:localhost,IP:127.0.0.1"):
    base = os.path.join(d, name)
    openssl("req", "-new", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:P-256", "-nodes",
            "-subj", "/O=vte/CN=" + name, "-keyout", base + ".key", "-out", base + ".csr")
    with open(base + ".ext", "w") as f:
        f.write("subjectAltName=%s\nbasicConstraints=CA:FALSE\n"
                "extendedKeyUsage=serverAuth,clientAuth\n" % alt)
    openssl("x509", "-req", "-in", base + ".csr", "-CA", ca[0], "-CAkey", ca[1],
            "-CAcreateserial", "-days", "1", "-extfile", base + ".ext", "-out", base + ".crt")
    return base + ".crt", base + ".key"


@pytest.fixture(scope="module")
def pki(tmp_path_factory):
    d = str(tmp_path_factory.mktemp("pki"))
    ca, other = make_ca(d, "vte-ca"), make_ca(d, "other-ca")
    return {"dir": d, "ca": ca, "other": other, "server": issue(d, ca, "vte-server"),
            "client": issue(d, ca, "vte-client"), "stranger": issue(d, other, "stranger")}


@pytest.fixture(scope="module")
def mtls_server(request, pki, repository):
    d = pki["dir"]
    config = os.path.join(d, "mtls.pbtxt")
    with open(config, "w") as f:
        f.write('listen_address: "127.0.0.1:0"\nmetrics_address: "127.0.0.1:0"\n'
                'admin_address: "none"\nmodel_repository: "%s"\nworker_threads: 1\n'
                'tls { cert_file: "%s" key_file: "%s" client_ca_file: "%s" '
                'require_client_cert: true }\n'
                % (repository, pki["server"][0], pki["server"][1], pki["ca"][0]))
    procs = Processes(d)
    port_file = os.path.join(d, "mtls.ports")
    try:
        proc = procs.start("mtls", [request.config.getoption("--vte_server"), "--config",
                                    config, "--port_file", port_file])
        ports = wait_for("mtls ports", lambda: read_port_file(port_file), 120,
                         alive=lambda: proc.poll() is None)
        yield "localhost:%d" % ports["grpc_port"]
    finally:
        procs.stop_all()
        if request.session.testsfailed:
            print(procs.logs(), file=sys.__stderr__)


def test_a_client_with_a_certificate_of_the_ca_is_served(mtls_server, pki):
    with vte_client.Client(mtls_server, tls_ca=pki["ca"][0], tls_cert=pki["client"][0],
                           tls_key=pki["client"][1], timeout=30.0) as c:
        assert "hopper" in [m.name for m in c.models()]
        obs, act = trajectory(20, seed=1)
        e = c.embed("hopper", obs, act)
        assert np.all(np.isfinite(e.mean))
        a = c.act("hopper", obs[:3], e.mean)
        assert a.actions.shape == (3, ACT_DIM)
    # PEM bytes work as well as paths
    with open(pki["ca"][0], "rb") as ca, open(pki["client"][0], "rb") as crt, \
            open(pki["client"][1], "rb") as key:
        with vte_client.Client(mtls_server, tls_ca=ca.read(), tls_cert=crt.read(),
                               tls_key=key.read(), timeout=30.0) as c:
            assert "hopper" in [m.name for m in c.models()]


@pytest.mark.parametrize("who", ["no certificate", "another CA's certificate",
                                 "trusting another CA", "plaintext"])
def test_everyone_else_is_refused(mtls_server, pki, who):
    kwargs = {
        "no certificate": dict(tls_ca=pki["ca"][0]),
        "another CA's certificate": dict(tls_ca=pki["ca"][0], tls_cert=pki["stranger"][0],
                                         tls_key=pki["stranger"][1]),
        "trusting another CA": dict(tls_ca=pki["other"][0], tls_cert=pki["client"][0],
                                    tls_key=pki["client"][1]),
        "plaintext": {},
    }[who]
    with vte_client.Client(mtls_server, timeout=10.0, **kwargs) as c:
        with pytest.raises(vte_client.UnavailableError):
            c.models()
