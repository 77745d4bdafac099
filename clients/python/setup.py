"""Generates the gRPC stubs from ../../proto at build time (never edited by hand)."""

import os
import pathlib

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = pathlib.Path(__file__).parent.resolve()
PROTO_DIR = (HERE / ".." / ".." / "proto").resolve()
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
        str(PROTO_DIR / "loadergym" / "v2" / "loadergym.proto"),
    ]
    if protoc.main(args) != 0:
        raise RuntimeError(f"protoc failed on {PROTO_DIR}")
    for d in [OUT / "loadergym", OUT / "loadergym" / "v2"]:
        (d / "__init__.py").touch()


class BuildWithStubs(build_py):
    def run(self):
        generate()
        super().run()


if os.environ.get("LOADER_GYM_SKIP_GENERATE") != "1":
    generate()

setup(cmdclass={"build_py": BuildWithStubs})
