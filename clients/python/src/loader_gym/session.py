"""A Session stream (one bidirectional gRPC call) for asynchronous steps in EnvPool's
manner, and the packed arrays a response carries.

`send` starts stepping some envs of a handle and does not wait: the server answers
it at once, and that answer is read (and any error in it raised) by the next call on
the stream. `recv` waits until `batch_size` envs sent are stepped and returns them
with their `env_ids`, in the order they finished. Responses come in request order.

A recv can be put on the stream ahead (`put_ahead`, answered by `take_ahead`), so
that its answer travels while the caller computes. grpcio only reads a stream's next
message when asked for it, so a reader thread asks for each message as soon as its
request is put and queues it: without it the answer waits for the ask, and a recv
put ahead saved nothing (0.96x in an EnvPool loop; 1.38-1.40x with it). The same
thread keeps grpcio's reads off the caller's thread, where an interrupt could break
the channel (`Session`), and can decode a recv's answer as it arrives (`decode`), so
that the caller finds it ready (1.04-1.09x in an EnvPool loop with the policy on an
accelerator).

An interrupt while a call is under way (Ctrl-C, an exception from a signal handler)
gives the stream up (`Session._whole`): its state is unknown, and the owner opens a
new stream for its next call."""

from __future__ import annotations

import collections
import queue
import threading
import weakref

import grpc
import numpy as np

from loadergym.v3 import loadergym_pb2 as pb

from .connection import LoaderGymError, ServerUnavailable

_CODES = {s.value[0]: s for s in grpc.StatusCode}
_END = object()


def _error(e: grpc.RpcError) -> LoaderGymError:
    if e.code() == grpc.StatusCode.UNAVAILABLE:
        return ServerUnavailable(e.details())
    return LoaderGymError(e.code(), e.details())


def _read_all(responses, inbox: queue.SimpleQueue, asked: queue.SimpleQueue, decode):
    """The reader thread: the stream's next message into `inbox` each time one is
    asked for (one per request put), then the error that ended the stream. A recv's
    answer goes with `decode` of it when there is a `decode` and it succeeds (the
    caller decodes again, and sees the error, when it fails). It holds no reference
    to the Session, which an abandoned Session's finalizer needs, nor may `decode`."""
    try:
        while asked.get():
            m = next(responses)
            decoded = None
            if decode is not None and m.WhichOneof("response") == "recv":
                r = m.recv
                try:
                    decoded = (r, decode(r))
                except Exception:  # noqa: BLE001, S110: the caller decodes it again and raises
                    pass
            inbox.put((m, decoded))
    except StopIteration:
        inbox.put(ServerUnavailable("session: the stream ended"))
    except grpc.RpcError as e:
        inbox.put(_error(e))


def or_give_up(work, give_up):
    """`work()`; an interrupt in it (a KeyboardInterrupt, an exception from a signal
    handler: anything but the server's LoaderGymError) calls `give_up()` before it
    goes on up."""
    try:
        return work()
    except LoaderGymError:
        raise
    except BaseException:
        give_up()
        raise


def _end(requests: queue.SimpleQueue, asked: queue.SimpleQueue):
    """Ends the request stream, and the reader thread once the stream is over."""
    requests.put(_END)
    asked.put(False)


class Session:
    """One Session stream on a connection; `close()` ends it (the server frees what
    was created on it; handles created by unary calls stay).

    Its messages are read on a thread of its own, never on the caller's: grpcio's
    blocking read takes and releases locks in Python, and an interrupt there (Ctrl-C
    lands on the main thread) can leave one held, after which every call on the
    channel hangs (random-time interrupts of a step loop hung it within the first 4
    in each of 3 runs when the caller read). The caller waits on a queue, where an
    interrupt is safe."""

    def __init__(self, conn, decode=None):
        """`decode`, when given, is applied on the reader thread to each recv's answer
        (a StepResponse) as it arrives, so that the work is done while the caller
        computes; `decoded` hands its result over. It must hold no reference to the
        Session or its owner (the reader thread would keep them alive)."""
        self._requests: queue.SimpleQueue = queue.SimpleQueue()
        self._responses = conn.stub.Session(iter(self._requests.get, _END))
        # True for each message the reader thread is to read; False ends it.
        self._asked: queue.SimpleQueue = queue.SimpleQueue()
        # The reader thread's messages, each with its answer's decoding or None; the
        # error that ended the stream, once seen.
        self._inbox: queue.SimpleQueue = queue.SimpleQueue()
        threading.Thread(
            target=_read_all, args=(self._responses, self._inbox, self._asked, decode), name="loader-gym-session-reader", daemon=True
        ).start()
        # The last recv answer read with its decoding, until `decoded` takes it.
        self._decoded = None
        # An abandoned session still ends its stream (and grpc's thread feeding it).
        self._end = weakref.finalize(self, _end, self._requests, self._asked)
        # What each request put and not yet answered is, in order: "send", or
        # "ahead" (a recv put ahead).
        self._expect: collections.deque[str] = collections.deque()
        self._ended: LoaderGymError | None = None
        self._closed = False

    def _next(self) -> pb.SessionResponse:
        if self._ended is None:
            got = self._inbox.get()
            if isinstance(got, tuple):
                message, decoded = got
                if decoded is not None:
                    self._decoded = decoded
                return message
            self._ended = got
        raise self._ended

    def decoded(self, r: pb.StepResponse):
        """The reader thread's `decode` of the recv answer `r`, if it made one
        (taken once), else None."""
        d, self._decoded = self._decoded, None
        return d[1] if d is not None and d[0] is r else None

    @staticmethod
    def _unwrap(r: pb.SessionResponse, want: str):
        kind = r.WhichOneof("response")
        if kind == "error":
            code = _CODES.get(r.error.code, grpc.StatusCode.UNKNOWN)
            if code == grpc.StatusCode.UNAVAILABLE:
                raise ServerUnavailable(r.error.message)
            raise LoaderGymError(code, r.error.message, tuple(r.error.failed_send_env_ids))
        if kind != want:
            raise LoaderGymError(grpc.StatusCode.INTERNAL, f"session: expected a {want} response, got {kind}")
        return getattr(r, want)

    def _acks(self):
        """Reads the answers to the sends put before anything else still unanswered;
        raises the first error among them."""
        first = None
        while self._expect and self._expect[0] == "send":
            self._expect.popleft()
            try:
                self._unwrap(self._next(), "send")
            except LoaderGymError as e:
                first = first or e
        if first is not None:
            raise first

    def _put(self, **request):
        if self._closed:
            raise LoaderGymError(grpc.StatusCode.FAILED_PRECONDITION, "session: closed")
        self._requests.put(pb.SessionRequest(**request))
        self._asked.put(True)

    @property
    def closed(self) -> bool:
        """Whether the stream is over: closed, or given up after an interrupt."""
        return self._closed

    def _whole(self, work):
        """`work()`, which puts requests on the stream or reads their answers, done
        whole or the stream given up: an interrupt in it (a KeyboardInterrupt, an
        exception from a signal handler) closes the stream, as a request put and not
        counted, or an answer left unread, would be taken as the next request's."""
        return or_give_up(work, self.close)

    def call(self, kind: str, request):
        """A request (`kind`: "step", "recv", ...) and its answer."""
        if "ahead" in self._expect:
            raise RuntimeError(f"session: a recv put ahead is not yet taken; take it before a {kind}")
        return self._whole(lambda: self._answer(kind, request))

    def _answer(self, kind: str, request):
        self._put(**{kind: request})
        try:
            self._acks()
        except LoaderGymError:
            self._next()  # this request's own answer, read to keep the stream in step
            raise
        return self._unwrap(self._next(), kind)

    def send(self, request: pb.SendRequest):
        """Starts stepping; its answer (or error) is read by the next call."""
        self._whole(lambda: self._expecting("send", send=request))

    def _expecting(self, what: str, **request):
        self._put(**request)
        self._expect.append(what)

    def recv(self, request: pb.RecvRequest) -> pb.StepResponse:
        """The next `batch_size` envs stepped."""
        return self.call("recv", request)

    def put_ahead(self, request: pb.RecvRequest):
        """Puts a recv (with the send it carries, if any) on the stream now; each
        `take_ahead` returns the answer of the oldest one put. The server answers
        requests in order, so it is for envs sent before it."""
        self._whole(lambda: self._expecting("ahead", recv=request))

    def take_ahead(self) -> pb.StepResponse:
        """The answer to the oldest recv put ahead, once the answers to the sends
        before it are read (the first error among them raised, as `call` does)."""
        if "ahead" not in self._expect:
            raise RuntimeError("session: no recv is put ahead")
        return self._whole(self._ahead_answer)

    def _ahead_answer(self):
        try:
            self._acks()
        except LoaderGymError:
            self._expect.popleft()
            self._next()  # the recv's own answer, read to keep the stream in step
            raise
        self._expect.popleft()
        return self._unwrap(self._next(), "recv")

    def close(self):
        if not self._closed:
            self._closed = True
            self._end()  # the finalizer's work, done now and once
            try:
                self._responses.cancel()
            except Exception:  # noqa: BLE001
                pass
            # A read after this (none is made) gets an error, not a wait for a reader
            # that may have ended.
            self._inbox.put(LoaderGymError(grpc.StatusCode.FAILED_PRECONDITION, "session: closed"))


def floats(b: bytes, shape) -> np.ndarray:
    """Little-endian float32 bytes as an array, without copying (read-only)."""
    return np.frombuffer(b, dtype="<f4").reshape(shape)


def flags(b: bytes) -> np.ndarray:
    """One byte 0 or 1 per flag, as booleans, without copying (read-only)."""
    return np.frombuffer(b, dtype=np.bool_)


def step_arrays(r: pb.StepResponse, n: int, obs_len: int, writable: bool = True):
    """observations (n, K), rewards, terminated, truncated, has_final and final
    observations (n, K) or None, from a packed or a plain step response. Packed
    arrays are views of the response's bytes; `writable` copies them (one memcpy
    each: what torch.as_tensor and in-place wrappers need)."""
    if r.HasField("packed"):
        p = r.packed
        own = (lambda a: a.copy()) if writable else (lambda a: a)
        final = own(floats(p.final_observations, (n, obs_len))) if p.final_observations else None
        return (
            own(floats(p.observations, (n, obs_len))),
            own(floats(p.rewards, (n,))),
            own(flags(p.terminated)),
            own(flags(p.truncated)),
            flags(p.has_final),
            final,
        )
    final = np.array(r.final_observations, dtype=np.float32).reshape(n, obs_len) if len(r.final_observations) else None
    return (
        np.array(r.observations, dtype=np.float32).reshape(n, obs_len),
        np.array(r.rewards, dtype=np.float32),
        np.array(r.terminated, dtype=bool),
        np.array(r.truncated, dtype=bool),
        np.array(r.has_final, dtype=bool),
        final,
    )


def reset_observations(r: pb.ResetResponse, n: int, obs_len: int) -> np.ndarray:
    """The observations of a packed or a plain reset response, (n, K), writable."""
    if r.HasField("packed"):
        return floats(r.packed.observations, (n, obs_len)).copy()
    return np.array(r.observations, dtype=np.float32).reshape(n, obs_len)
