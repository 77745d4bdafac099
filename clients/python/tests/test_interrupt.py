"""An interrupt while a call waits on the Session stream (Ctrl-C in a notebook, an
exception raised by a signal handler): the env goes on working, and every later
answer is its own request's. Each env here is compared with a fresh one given the
same seed and actions after the interrupt, bit for bit. And grpcio never reads a
stream on the caller's thread, where an interrupt could break the channel.

The interrupt is `Interrupted`, a BaseException as KeyboardInterrupt is, so that one
escaping by mistake fails its test instead of stopping pytest."""

import numpy as np
import pytest

from loader_gym import LoaderGymEnv, LoaderGymVectorEnv, SB3VecEnv
from loader_gym.session import Session


class Interrupted(BaseException):
    """Stands in for KeyboardInterrupt."""


def acts(n: int, t: int = 0) -> np.ndarray:
    return np.sin(0.7 * np.arange(n) + 0.13 * t).astype(np.float32).reshape(n, 1)


def interrupt_next_wait(monkeypatch):
    """The next wait for an answer on any Session raises Interrupted, the request
    already on the stream and its answer left unread (as an interrupt leaves it)."""
    real = Session._next

    def once(self):
        monkeypatch.setattr(Session, "_next", real)
        raise Interrupted

    monkeypatch.setattr(Session, "_next", once)


def same_steps(env, ref, n: int, steps: int = 4):
    """reset(seed=3) and `steps` steps of `env` equal `ref`'s, bit for bit."""
    o, _ = env.reset(seed=3)
    r, _ = ref.reset(seed=3)
    assert np.array_equal(o, r)
    for t in range(steps):
        got, want = env.step(acts(n, t)), ref.step(acts(n, t))
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1]), f"step {t}"


def test_an_interrupted_vector_step_leaves_the_next_answers_their_own(address, monkeypatch):
    n = 8
    env, ref = (LoaderGymVectorEnv(n, "st14", address=address) for _ in range(2))
    try:
        env.reset(seed=1)
        env.step(acts(n))
        interrupt_next_wait(monkeypatch)
        with pytest.raises(Interrupted):
            env.step(acts(n, 1))
        # The stream was given up; the handle and its envs stay.
        assert env._b.session is None
        same_steps(env, ref, n)
    finally:
        env.close()
        ref.close()


def test_an_interrupted_single_env_step_leaves_the_next_answers_their_own(address, monkeypatch):
    env, ref = LoaderGymEnv("st14", address=address), LoaderGymEnv("st14", address=address)
    try:
        env.reset(seed=1)
        env.step(acts(1)[0])
        interrupt_next_wait(monkeypatch)
        with pytest.raises(Interrupted):
            env.step(acts(1, 1)[0])
        o, _ = env.reset(seed=3)
        r, _ = ref.reset(seed=3)
        assert np.array_equal(o, r)
        for t in range(4):
            got, want = env.step(acts(1, t)[0]), ref.step(acts(1, t)[0])
            assert np.array_equal(got[0], want[0]) and got[1] == want[1], f"step {t}"
    finally:
        env.close()
        ref.close()


def test_an_interrupted_sb3_step_wait_leaves_the_next_answers_their_own(address, monkeypatch):
    n = 8
    env, ref = (SB3VecEnv(n, "st14", address=address, seed=1) for _ in range(2))
    try:
        env.reset()
        env.step(acts(n))
        interrupt_next_wait(monkeypatch)
        with pytest.raises(Interrupted):
            env.step(acts(n, 1))  # step_async's send, then step_wait's recv
        assert env._b.in_flight == 0, "the envs in flight on the lost stream are forgotten"
        assert np.array_equal(env.reset(), ref.reset())
        for t in range(4):
            got, want = env.step(acts(n, t)), ref.step(acts(n, t))
            assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1]), f"step {t}"
    finally:
        env.close()
        ref.close()


def test_an_envpool_loop_interrupted_in_a_recv_put_ahead_starts_again(address, monkeypatch):
    n, batch = 12, 4

    def loop(env, steps, interrupt_at=None):
        out = []
        env.async_reset(seed=3)
        for k in range(steps):
            if k == interrupt_at:
                # Recvs are put ahead by now: this one waits in take_ahead.
                assert env._b._ahead
                interrupt_next_wait(monkeypatch)
            obs, rew, term, trunc, info = env.recv()
            out.append((info["env_id"].copy(), obs.copy(), rew.copy()))
            env.send(acts(len(info["env_id"]), k))
        return out

    env, ref = (LoaderGymVectorEnv(n, "st14", address=address, batch_size=batch) for _ in range(2))
    try:
        with pytest.raises(Interrupted):
            loop(env, 20, interrupt_at=10)
        assert env._b.in_flight == 0 and env._b.session is None
        got, want = loop(env, 20), loop(ref, 20)
        for k, (g, w) in enumerate(zip(got, want)):
            assert all(np.array_equal(a, b) for a, b in zip(g, w)), f"recv {k}"
    finally:
        env.close()
        ref.close()


def test_grpc_never_reads_the_stream_on_the_callers_thread(address):
    """grpcio's blocking read takes and releases its locks in Python: an interrupt
    in it (Ctrl-C lands on the main thread) could leave one held, and every call on
    the channel then hung (random-time SIGINTs in a step loop hung it within the
    first 4 in each of 3 runs while the caller read). Every read of every kind of
    call here happens on another thread."""
    import threading

    readers = []

    class Watched:
        def __init__(self, call):
            self._call = call

        def __next__(self):
            readers.append(threading.current_thread())
            return next(self._call)

        def __iter__(self):
            return self

        def cancel(self):
            return self._call.cancel()

    n, batch = 6, 2
    env = LoaderGymVectorEnv(n, "st14", address=address, batch_size=batch)
    sb3 = SB3VecEnv(n, "st14", address=address, seed=1)
    one = LoaderGymEnv("st14", address=address)
    try:
        for conn in (env._b.conn, sb3._b.conn, one._conn):
            open_stream = conn.stub.Session
            conn.stub.Session = lambda requests, open_stream=open_stream: Watched(open_stream(requests))
        env.reset(seed=1)
        env.step(acts(n))
        env.async_reset(seed=2)
        for k in range(8):  # sends, recvs, recvs put ahead
            ids = env.recv()[4]["env_id"]
            env.send(acts(len(ids), k), ids)
        sb3.reset()
        sb3.step(acts(n))
        one.reset(seed=1)
        one.step(acts(1)[0])
        assert len(readers) >= 12
        assert threading.main_thread() not in readers
    finally:
        env.close()
        sb3.close()
        one.close()


def test_a_read_on_a_closed_session_raises_instead_of_waiting(address):
    from loader_gym import Connection, LoaderGymError

    conn = Connection(address)
    try:
        s = Session(conn)
        s.close()
        s._expect.append("ahead")  # as if a recv put ahead were still unanswered
        with pytest.raises(LoaderGymError, match="session: closed"):
            s.take_ahead()
    finally:
        conn.close()
