#!/usr/bin/python3
"""Generates the Python stubs of vte.v1.VteService into a package folder:
the messages of proto/vte/v1/vte_service.proto and of every file it imports
(*_pb2.py) and the gRPC service (vte_service_pb2_grpc.py).

  generate_stubs.py --proto_root DIR --out DIR [--protoc BIN]
                    [--grpc_python_plugin BIN]

The stubs live inside the SDK (vte_client._proto) rather than as a
top-level `vte` package, so the absolute imports protoc writes between
them (`from vte.v1 import x_pb2`) are rewritten to relative ones.

Compilers: the system protoc with grpc_python_plugin (Debian's
protobuf-compiler and protobuf-compiler-grpc), which match the protobuf and
grpcio runtimes Debian ships. Without them, grpc_tools.protoc
(python3-grpc-tools), whose bundled protoc predates proto3 `optional` and so
is refused for a proto that uses it. Used by setup.py (pip install) and by
the CMake build (tests/python/CMakeLists.txt); exits non-zero with the
reason on any failure, leaving `--out` untouched.
"""
import argparse
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import tempfile

SERVICE_PROTO = "vte/v1/vte_service.proto"

_IMPORT = re.compile(r'^\s*import\s+(?:public\s+|weak\s+)?"([^"]+)"\s*;', re.M)
_OPTIONAL = re.compile(r"^\s*optional\s", re.M)


class StubError(Exception):
    """A stub generation failure, with the reason for the user."""


def import_closure(proto_root, proto):
    """`proto` and every project .proto it imports, transitively, as paths
    relative to `proto_root`, in discovery order. google/protobuf/* imports
    come with the protobuf runtime and are left out."""
    seen, order, todo = set(), [], [proto]
    while todo:
        rel = todo.pop(0)
        if rel in seen or rel.startswith("google/protobuf/"):
            continue
        seen.add(rel)
        order.append(rel)
        path = os.path.join(proto_root, rel)
        try:
            with open(path, encoding="utf-8") as f:
                text = f.read()
        except OSError as e:
            raise StubError("cannot read %s: %s" % (path, e)) from e
        todo.extend(_IMPORT.findall(text))
    return order


def _uses_optional(proto_root, protos):
    for rel in protos:
        with open(os.path.join(proto_root, rel), encoding="utf-8") as f:
            if _OPTIONAL.search(f.read()):
                return rel
    return None


def _compiler_command(protoc, plugin, proto_root, protos):
    """The protoc command line (without output flags' values filled in)."""
    protoc = protoc or shutil.which("protoc")
    plugin = plugin or shutil.which("grpc_python_plugin")
    if protoc and plugin:
        return [protoc, "--plugin=protoc-gen-grpc_python=" + plugin]
    if importlib.util.find_spec("grpc_tools") is None:
        raise StubError(
            "no protoc with grpc_python_plugin on PATH and no grpc_tools: install "
            "Debian's protobuf-compiler and protobuf-compiler-grpc")
    offending = _uses_optional(proto_root, protos)
    if offending:
        raise StubError(
            "%s uses proto3 `optional`, which grpc_tools' bundled protoc does not "
            "support: install protoc and grpc_python_plugin (Debian's "
            "protobuf-compiler, protobuf-compiler-grpc)" % offending)
    return [sys.executable, "-m", "grpc_tools.protoc"]


def _relocate(path, package):
    """Moves a generated module out of `package` (e.g. "vte.v1"): imports
    `from vte.v1 import x_pb2 as y` become `from . import x_pb2 as y`, and
    the module name given to the message classes ('vte.v1.x_pb2') becomes
    the module's own."""
    with open(path, encoding="utf-8") as f:
        text = f.read()
    text = re.sub(r"^from %s import " % re.escape(package), "from . import ", text, flags=re.M)
    text = re.sub(r"'%s\.\w+_pb2'" % re.escape(package), "__name__", text)
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)


def generate(proto_root, out, protoc=None, grpc_python_plugin=None):
    """Writes the stubs into the folder `out` (replaced as a whole)."""
    protos = import_closure(proto_root, SERVICE_PROTO)
    folders = {os.path.dirname(p) for p in protos}
    if len(folders) != 1:
        raise StubError("the service's protos span several folders (%s); the stub "
                        "package is flat" % ", ".join(sorted(folders)))
    folder = folders.pop()
    command = _compiler_command(protoc, grpc_python_plugin, proto_root, protos)
    parent = os.path.dirname(os.path.abspath(out))
    os.makedirs(parent, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=parent, prefix=".stubs_") as tmp:
        result = subprocess.run(
            command + ["-I", proto_root, "--python_out=" + tmp,
                       "--grpc_python_out=" + tmp, SERVICE_PROTO]
            + [p for p in protos if p != SERVICE_PROTO],
            capture_output=True, text=True)
        if result.returncode != 0:
            raise StubError("%s failed:\n%s" % (" ".join(command), result.stderr))
        generated = os.path.join(tmp, folder)
        package = folder.replace("/", ".")
        # only the service proto's _grpc module declares anything
        for name in os.listdir(generated):
            if name.endswith("_pb2_grpc.py") and name != "vte_service_pb2_grpc.py":
                os.remove(os.path.join(generated, name))
        for name in sorted(os.listdir(generated)):
            _relocate(os.path.join(generated, name), package)
        with open(os.path.join(generated, "__init__.py"), "w", encoding="utf-8") as f:
            f.write('"""Generated from %s by python/generate_stubs.py. Do not edit."""\n'
                    % ", ".join(protos))
        staged = os.path.join(tmp, "package")
        os.rename(generated, staged)
        if os.path.isdir(out):
            shutil.rmtree(out)
        os.rename(staged, out)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--proto_root", required=True, help="folder holding vte/v1/*.proto")
    parser.add_argument("--out", required=True, help="package folder to write")
    parser.add_argument("--protoc", help="protoc binary (default: from PATH)")
    parser.add_argument("--grpc_python_plugin", help="grpc_python_plugin binary (default: from PATH)")
    args = parser.parse_args()
    try:
        generate(args.proto_root, args.out, args.protoc, args.grpc_python_plugin)
    except StubError as e:
        print("generate_stubs: %s" % e, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
