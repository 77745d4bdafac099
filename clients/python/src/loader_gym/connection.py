"""Connecting to a loader-gym server: at an address, or a local `loader-gym serve`
started on a free loopback port and stopped on close (the embedded default).

An embedded server never outlives this process: it is stopped on `close()`, when its
`Connection` is garbage-collected, and at interpreter exit; and it stops itself when
this process dies in any other way (SIGKILL, a crash), because it is started with
`--parent-pid` (it exits once this process is no longer its parent) and
`--exit-with-stdin` (it exits when the pipe on its standard input closes).

A remote server may require TLS and a bearer token: `tls_roots=` names the PEM file
of the CA that signed its certificate (or `tls=True` trusts the system's roots), and
`token=` (or $LOADER_GYM_TOKEN) is sent as `authorization: Bearer <token>` on every
call."""

from __future__ import annotations

import collections
import os
import pathlib
import shutil
import subprocess
import threading
import weakref

import grpc

from loadergym.v3 import loadergym_pb2 as pb
from loadergym.v3 import loadergym_pb2_grpc as pb_grpc

PROTOCOL_VERSION = 3


class LoaderGymError(RuntimeError):
    """A server error, carrying the gRPC status code and the server's message; on a
    recv, `failed_send_env_ids` names the envs of the earlier send that failed (they
    are no longer in flight), else it is empty."""

    def __init__(self, code: grpc.StatusCode, message: str, failed_send_env_ids: tuple[int, ...] = ()):
        super().__init__(f"{code.name}: {message}")
        self.code = code
        self.message = message
        self.failed_send_env_ids = tuple(failed_send_env_ids)

    def __reduce__(self):
        # Pickles whole (Ray and multiprocessing send exceptions between processes).
        return (type(self), (self.code, self.message, self.failed_send_env_ids))


class ServerNotFound(RuntimeError):
    """No `loader-gym` binary to start an embedded server with."""


class ServerUnavailable(ConnectionError):
    """The server could not be reached."""


class ProtocolMismatch(RuntimeError):
    """The server speaks another protocol version."""


#: The latest revision this client registers ids for (a server may have newer ones).
REVISION = 6


def require_revision(conn, revision: int = 0) -> None:
    """Raises ProtocolMismatch when the config asks for a revision this client knows
    and the server does not (an older server; 0, the latest, every server has). A
    number neither knows is left to the server to refuse, naming the field."""
    latest = getattr(conn.info, "latest_revision", 0)
    if isinstance(revision, int) and latest < revision <= REVISION:
        raise ProtocolMismatch(f"revision = {revision}: this server's latest revision is {latest} (an older loader-gym)")


def packaged_binary() -> pathlib.Path:
    """Where `pip install` puts the `loader-gym` binary built with the package."""
    return pathlib.Path(__file__).resolve().parent / "bin" / "loader-gym"


def _native_on_path():
    """The first `loader-gym` on the PATH that is the binary, not a script (the
    package's own console script is one: it would only come back here)."""
    for d in os.environ.get("PATH", "").split(os.pathsep):
        candidate = shutil.which("loader-gym", path=d) if d else None
        if candidate:
            try:
                with open(candidate, "rb") as f:
                    if f.read(2) != b"#!":
                        return candidate
            except OSError:
                continue
    return None


def find_binary() -> str:
    """The `loader-gym` binary: $LOADER_GYM_BIN, the one built into this package,
    the PATH, or a cargo target directory above the working directory or this file."""
    env = os.environ.get("LOADER_GYM_BIN")
    if env:
        if not os.path.isfile(env):
            raise ServerNotFound(f"LOADER_GYM_BIN={env} does not exist; build it with `cargo build --release`")
        return env
    packaged = packaged_binary()
    if packaged.is_file() and os.access(packaged, os.X_OK):
        return str(packaged)
    on_path = _native_on_path()
    if on_path:
        return on_path
    for base in [pathlib.Path.cwd(), *pathlib.Path.cwd().parents, pathlib.Path(__file__).resolve().parent, *pathlib.Path(__file__).resolve().parents]:
        candidate = base / "target" / "release" / "loader-gym"
        if candidate.is_file():
            return str(candidate)
    raise ServerNotFound("no loader-gym binary: reinstall the package (`pip install ./clients/python` builds one into it), set LOADER_GYM_BIN, or put loader-gym on the PATH")


class EmbeddedServer:
    """A `loader-gym serve` child on a free loopback port, owned by this process.

    `stop()` closes its standard input (the server drains and exits), then
    terminates and finally kills it if it lingers. Only the process that started it
    stops it: a forked child holding a copy of this object (a multiprocessing
    worker) leaves the parent's server alone."""

    def __init__(self, binary: str, shutdown_grace_s: float = 1.0):
        self.owner = os.getpid()
        args = [binary, "serve", "--listen", "127.0.0.1:0", "--parent-pid", str(self.owner), "--exit-with-stdin", "--shutdown-grace-s", str(shutdown_grace_s)]
        self.process = subprocess.Popen(args, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, close_fds=True)
        self._drain = None
        try:
            line = self.process.stdout.readline()
            if not line.startswith("listening on "):
                raise ServerUnavailable(f"{binary} serve did not start (printed {line!r}, exit code {self.process.poll()})")
            self.address = line.split()[-1]
            # Keep draining stdout so the server never blocks on a full pipe.
            self._drain = threading.Thread(target=self.process.stdout.read, daemon=True, name="loader-gym-stdout")
            self._drain.start()
        except BaseException:
            self.stop()
            raise

    @property
    def pid(self) -> int:
        return self.process.pid

    def stop(self, timeout_s: float = 5.0):
        """Stops the server and releases its pipes; safe to call twice."""
        p = self.process
        if p is None:
            return
        self.process = None
        if os.getpid() != self.owner:
            return
        try:
            if p.stdin is not None:
                p.stdin.close()  # the server's lifeline: it drains and exits
            p.wait(timeout=timeout_s)
        except (subprocess.TimeoutExpired, OSError):
            p.terminate()
            try:
                p.wait(timeout=2.0)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        if self._drain is not None:
            self._drain.join(timeout=1.0)
        if p.stdout is not None:
            p.stdout.close()


def call(fn, request, timeout: float | None = None):
    """Calls a unary RPC, turning gRPC errors into LoaderGymError."""
    try:
        return fn(request, timeout=timeout)
    except grpc.RpcError as e:  # noqa: PERF203
        if e.code() == grpc.StatusCode.UNAVAILABLE:
            raise ServerUnavailable(e.details()) from None
        raise LoaderGymError(e.code(), e.details()) from None


class _Details(collections.namedtuple("_Details", ("method", "timeout", "metadata", "credentials", "wait_for_ready", "compression")), grpc.ClientCallDetails):
    pass


class _Bearer(grpc.UnaryUnaryClientInterceptor, grpc.UnaryStreamClientInterceptor, grpc.StreamUnaryClientInterceptor, grpc.StreamStreamClientInterceptor):
    """Adds the bearer token to every call's metadata."""

    def __init__(self, token: str):
        self._entry = ("authorization", f"Bearer {token}")

    def _with_token(self, d):
        metadata = list(d.metadata or []) + [self._entry]
        return _Details(d.method, d.timeout, metadata, d.credentials, getattr(d, "wait_for_ready", None), getattr(d, "compression", None))

    def intercept_unary_unary(self, continuation, details, request):
        return continuation(self._with_token(details), request)

    def intercept_unary_stream(self, continuation, details, request):
        return continuation(self._with_token(details), request)

    def intercept_stream_unary(self, continuation, details, requests):
        return continuation(self._with_token(details), requests)

    def intercept_stream_stream(self, continuation, details, requests):
        return continuation(self._with_token(details), requests)


def _roots(tls_roots) -> bytes:
    if isinstance(tls_roots, bytes):
        return tls_roots
    path = pathlib.Path(tls_roots)
    if not path.is_file():
        raise FileNotFoundError(f"tls_roots={tls_roots}: no such PEM file")
    return path.read_bytes()


class Connection:
    """A channel to a server, started locally when no address is given.

    `token`: the bearer token (default $LOADER_GYM_TOKEN); `tls_roots`: a PEM file
    (or its bytes) of the CA to trust, `tls=True` for the system's roots;
    `tls_server_name`: the name the server's certificate carries, when the address
    is an IP."""

    def __init__(
        self,
        address: str | None = None,
        connect_timeout_s: float = 10.0,
        token: str | None = None,
        tls_roots: str | bytes | os.PathLike | None = None,
        tls: bool = False,
        tls_server_name: str | None = None,
    ):
        self.process = None
        self._server = None
        self._finalizer = None
        token = token if token is not None else os.environ.get("LOADER_GYM_TOKEN") or None
        self._settings = {"connect_timeout_s": connect_timeout_s, "token": token, "tls_roots": tls_roots, "tls": tls, "tls_server_name": tls_server_name}
        if address is None:
            self._server = EmbeddedServer(find_binary())
            # Stops the server when this object is collected, and at interpreter exit.
            self._finalizer = weakref.finalize(self, self._server.stop)
            self.process = self._server.process
            address = self._server.address
        self.address = address
        self.channel = None
        try:
            options = [("grpc.max_receive_message_length", 64 << 20), ("grpc.max_send_message_length", 64 << 20)]
            if tls or tls_roots is not None:
                if tls_server_name:
                    options.append(("grpc.ssl_target_name_override", tls_server_name))
                credentials = grpc.ssl_channel_credentials(root_certificates=_roots(tls_roots) if tls_roots is not None else None)
                self.channel = grpc.secure_channel(address, credentials, options=options)
            else:
                self.channel = grpc.insecure_channel(address, options=options)
            self._raw_channel = self.channel
            if token:
                self.channel = grpc.intercept_channel(self.channel, _Bearer(token))
            self.stub = pb_grpc.LoaderGymStub(self.channel)
            # The first call waits for the channel to connect. (grpc's
            # channel_ready_future polls the channel's state every 0.2 s, which made
            # every connection take 200 ms.)
            try:
                info = self.stub.GetServerInfo(pb.GetServerInfoRequest(), timeout=connect_timeout_s, wait_for_ready=True)
            except grpc.RpcError as e:
                if e.code() in (grpc.StatusCode.DEADLINE_EXCEEDED, grpc.StatusCode.UNAVAILABLE):
                    raise ServerUnavailable(f"no loader-gym server reachable at {address} within {connect_timeout_s} s") from None
                raise LoaderGymError(e.code(), e.details()) from None
            if info.protocol_version != PROTOCOL_VERSION:
                raise ProtocolMismatch(f"server at {address} speaks protocol {info.protocol_version}, this client speaks {PROTOCOL_VERSION}")
            self.info = info
        except BaseException:
            self.close()  # nothing started here outlives a failed connection
            raise

    def close(self):
        """Closes the channel and stops an embedded server; safe to call twice."""
        if getattr(self, "channel", None) is not None:
            getattr(self, "_raw_channel", self.channel).close()
            self.channel = None
        if getattr(self, "_finalizer", None) is not None:
            self._finalizer()  # runs EmbeddedServer.stop once
            self._finalizer = None
        self.process = None

    def __reduce__(self):
        """Pickles as the address and settings: the copy connects to the same server
        (an embedded server stays owned by the process that started it)."""
        s = dict(self._settings)
        if s["tls_roots"] is not None and not isinstance(s["tls_roots"], bytes):
            s["tls_roots"] = _roots(s["tls_roots"])
        return (_reconnect, (self.address, s))

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _reconnect(address: str, settings: dict) -> Connection:
    return Connection(address, **settings)
