"""Connecting to a loader-gym server: at an address, or a local `loader-gym serve`
started on a free loopback port and stopped on close (the embedded default)."""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess
import threading

import grpc

from loadergym.v2 import loadergym_pb2 as pb
from loadergym.v2 import loadergym_pb2_grpc as pb_grpc

PROTOCOL_VERSION = 1


class LoaderGymError(RuntimeError):
    """A server error, carrying the gRPC status code and the server's message."""

    def __init__(self, code: grpc.StatusCode, message: str):
        super().__init__(f"{code.name}: {message}")
        self.code = code
        self.message = message


class ServerNotFound(RuntimeError):
    """No `loader-gym` binary to start an embedded server with."""


class ServerUnavailable(ConnectionError):
    """The server could not be reached."""


class ProtocolMismatch(RuntimeError):
    """The server speaks another protocol version."""


def find_binary() -> str:
    """The `loader-gym` binary: $LOADER_GYM_BIN, the PATH, or a cargo target dir above here."""
    env = os.environ.get("LOADER_GYM_BIN")
    if env:
        if not os.path.isfile(env):
            raise ServerNotFound(f"LOADER_GYM_BIN={env} does not exist; build it with `cargo build --release`")
        return env
    on_path = shutil.which("loader-gym")
    if on_path:
        return on_path
    for base in [pathlib.Path.cwd(), *pathlib.Path.cwd().parents, pathlib.Path(__file__).resolve().parent, *pathlib.Path(__file__).resolve().parents]:
        candidate = base / "target" / "release" / "loader-gym"
        if candidate.is_file():
            return str(candidate)
    raise ServerNotFound("no loader-gym binary: set LOADER_GYM_BIN, put loader-gym on the PATH, or run `cargo build --release` in the repository")


def call(fn, request, timeout: float | None = None):
    """Calls a unary RPC, turning gRPC errors into LoaderGymError."""
    try:
        return fn(request, timeout=timeout)
    except grpc.RpcError as e:  # noqa: PERF203
        if e.code() == grpc.StatusCode.UNAVAILABLE:
            raise ServerUnavailable(e.details()) from None
        raise LoaderGymError(e.code(), e.details()) from None


class Connection:
    """A channel to a server, started locally when no address is given."""

    def __init__(self, address: str | None = None, connect_timeout_s: float = 10.0):
        self.process = None
        if address is None:
            binary = find_binary()
            self.process = subprocess.Popen([binary, "serve", "--listen", "127.0.0.1:0"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
            line = self.process.stdout.readline()
            if not line.startswith("listening on "):
                self.process.kill()
                raise ServerUnavailable(f"{binary} serve did not start (printed {line!r})")
            address = line.split()[-1]
            # Keep draining stdout so the server never blocks on a full pipe.
            threading.Thread(target=self.process.stdout.read, daemon=True).start()
        self.address = address
        self.channel = grpc.insecure_channel(address, options=[("grpc.max_receive_message_length", 64 << 20), ("grpc.max_send_message_length", 64 << 20)])
        try:
            grpc.channel_ready_future(self.channel).result(timeout=connect_timeout_s)
        except grpc.FutureTimeoutError:
            self.close()
            raise ServerUnavailable(f"no loader-gym server reachable at {address} within {connect_timeout_s} s") from None
        self.stub = pb_grpc.LoaderGymStub(self.channel)
        info = call(self.stub.GetServerInfo, pb.GetServerInfoRequest())
        if info.protocol_version != PROTOCOL_VERSION:
            self.close()
            raise ProtocolMismatch(f"server at {address} speaks protocol {info.protocol_version}, this client speaks {PROTOCOL_VERSION}")
        self.info = info

    def close(self):
        """Closes the channel and stops an embedded server; safe to call twice."""
        if getattr(self, "channel", None) is not None:
            self.channel.close()
            self.channel = None
        if self.process is not None:
            self.process.terminate()
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
            self.process = None
