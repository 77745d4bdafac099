"""Builds the package: the gRPC stubs generated from ../../proto, and the
`loader-gym` server binary built by cargo from this checkout and shipped inside the
package (`loader_gym/bin/loader-gym`), so an installed client starts its server
with no PATH or environment variable. The wheel is therefore platform-specific.

Environment: LOADER_GYM_SKIP_GENERATE=1 skips the stubs; LOADER_GYM_SKIP_BINARY=1
skips the binary (the client then finds one through $LOADER_GYM_BIN or the PATH);
CARGO_TARGET_DIR is honoured by cargo as usual."""

import json
import os
import pathlib
import shutil
import subprocess
import sys

from setuptools import Distribution, setup
from setuptools.command.build_py import build_py

HERE = pathlib.Path(__file__).parent.resolve()
REPO = (HERE / ".." / "..").resolve()
PROTO_DIR = REPO / "proto"
OUT = HERE / "src"


def generate():
    from grpc_tools import protoc
    import grpc_tools

    OUT.mkdir(parents=True, exist_ok=True)
    include = pathlib.Path(grpc_tools.__file__).parent / "_proto"
    args = [
        "grpc_tools.protoc",
        f"-I{PROTO_DIR}",
        f"-I{include}",
        f"--python_out={OUT}",
        f"--grpc_python_out={OUT}",
        str(PROTO_DIR / "loadergym" / "v3" / "loadergym.proto"),
    ]
    if protoc.main(args) != 0:
        raise RuntimeError(f"protoc failed on {PROTO_DIR}")
    for d in [OUT / "loadergym", OUT / "loadergym" / "v3"]:
        (d / "__init__.py").touch()


def build_binary() -> pathlib.Path:
    """`cargo build --release --bin loader-gym` in the repository; the executable's path."""
    cargo = shutil.which("cargo") or str(pathlib.Path.home() / ".cargo" / "bin" / "cargo")
    if not os.path.exists(cargo):
        raise RuntimeError("building loader-gym needs cargo (https://rustup.rs), or set LOADER_GYM_SKIP_BINARY=1 and LOADER_GYM_BIN")
    print("building the loader-gym server with cargo (the first build takes minutes)", file=sys.stderr)
    cmd = [cargo, "build", "--release", "--bin", "loader-gym", "--message-format=json-render-diagnostics"]
    run = subprocess.run(cmd, cwd=REPO, stdout=subprocess.PIPE, text=True)
    if run.returncode != 0:
        raise RuntimeError(f"`{' '.join(cmd)}` failed in {REPO} (exit code {run.returncode})")
    exe = None
    for line in run.stdout.splitlines():
        msg = json.loads(line) if line.startswith("{") else {}
        if msg.get("reason") == "compiler-artifact" and msg.get("executable") and msg["target"]["name"] == "loader-gym":
            exe = pathlib.Path(msg["executable"])
    if exe is None or not exe.is_file():
        raise RuntimeError("cargo built no loader-gym executable")
    return exe


class BuildWithStubsAndBinary(build_py):
    def run(self):
        generate()
        super().run()
        if os.environ.get("LOADER_GYM_SKIP_BINARY") == "1":
            return
        exe = build_binary()
        dest = pathlib.Path(self.build_lib) / "loader_gym" / "bin" / "loader-gym"
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(exe, dest)
        # The release profile keeps line tables for profiling; the shipped copy needs none.
        strip = shutil.which("strip")
        if strip:
            subprocess.run([strip, "--strip-debug", str(dest)], check=False)
        dest.chmod(0o755)


class BinaryDistribution(Distribution):
    """A wheel tagged for this platform: it carries a native executable."""

    def has_ext_modules(self):
        return os.environ.get("LOADER_GYM_SKIP_BINARY") != "1"


if os.environ.get("LOADER_GYM_SKIP_GENERATE") != "1":
    generate()

setup(cmdclass={"build_py": BuildWithStubsAndBinary}, distclass=BinaryDistribution)
