"""setuptools hook of the SDK (metadata in pyproject.toml): build_py also
generates the gRPC stubs into the built package (vte_client/_proto) from
the project's proto/ folder, ../proto beside this one unless
VTE_PROTO_ROOT names another. Compilers as in generate_stubs.py."""
import os
import sys

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import generate_stubs  # noqa: E402


class BuildPyWithStubs(build_py):
    def run(self):
        super().run()
        proto_root = os.environ.get("VTE_PROTO_ROOT", os.path.join(HERE, os.pardir, "proto"))
        out = os.path.join(self.build_lib, "vte_client", "_proto")
        try:
            generate_stubs.generate(proto_root, out)
        except generate_stubs.StubError as e:
            sys.exit("vte_client: cannot generate the gRPC stubs: %s" % e)


setup(cmdclass={"build_py": BuildPyWithStubs})
