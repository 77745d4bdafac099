"""A Gymnasium vector env backed by one batched server handle (also the ids' vector
entry point, so `gymnasium.make_vec(id)` uses it), with EnvPool's asynchronous
`send`/`recv` beside `step`; the handle itself (`_Batch`) is shared with the
stable-baselines3 adapter (`sb3.py`).

Arrays come packed from the server (little-endian bytes) and are read with
`numpy.frombuffer`, no per-element conversion; the envs hand out writable copies
(one memcpy per array), which torch and in-place wrappers need."""

from __future__ import annotations

import collections
import functools

import grpc
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from loadergym.v3 import loadergym_pb2 as pb

from .connection import Connection, LoaderGymError, call, require_revision
from .env import RENDER_MODES, check_render_mode, frame, size_pair
from .session import Session, or_give_up, reset_observations, step_arrays
from .spaces import box, check_keywords, env_config, info_arrays, info_columns, info_dicts


class _Batch:
    """One server handle of `num_envs` envs; the config is checked before any server starts."""

    def __init__(self, owner: str, num_envs: int, machine: str, task: str, address: str | None, autoreset: str, config: dict):
        # What `close` reads, set before anything can fail.
        self.conn, self.session = None, None
        # What the Session's reader thread makes of each recv's answer (`Session`), if anything.
        self.decode = None
        token, tls_roots = config.pop("token", None), config.pop("tls_roots", None)
        check_keywords(owner, config)
        if not isinstance(num_envs, int) or isinstance(num_envs, bool) or num_envs < 1:
            raise ValueError(f"num_envs = {num_envs!r}: allowed a whole number from 1")
        cfg = env_config(machine, task, autoreset=autoreset, **config)
        self.conn = Connection(address, token=token, tls_roots=tls_roots)
        try:
            require_revision(self.conn, cfg.revision)
            made = call(self.conn.stub.CreateEnvs, pb.CreateEnvsRequest(config=cfg, num_envs=num_envs))
        except BaseException:
            self.close()
            raise
        self.handle, self.spec = made.handle, made.spec
        self.n, self.obs_len, self.act_len = num_envs, len(made.spec.observations), len(made.spec.actions)
        features = set(getattr(self.conn.info, "features", ()))
        self.packed, self.asynchronous = "packed_arrays" in features, "async_steps" in features
        # The envs of each send not yet received, oldest first (a send's envs come
        # back in its order, and sends finish in the order sent).
        self._sends: collections.deque[list[int]] = collections.deque()
        self._flying = np.zeros(num_envs, dtype=bool)
        # The last send, not yet transmitted: it goes with the next recv.
        self._unsent = None
        # The batch sizes of the recvs put ahead on the stream and not yet taken,
        # oldest first; and the batch size a recv carried by the next send asks for.
        self._ahead: collections.deque[int] = collections.deque()
        self._carry = None
        # How many of those were put before a send failed (they may be refused).
        self._stale = 0

    @property
    def in_flight(self) -> int:
        """Envs sent and not yet received."""
        return int(self._flying.sum())

    def _idle(self, what: str):
        if self.in_flight:
            raise RuntimeError(f"{what}: {self.in_flight} envs are sent and not yet received; recv them first")

    def reset(self, seed=None, mask=None):
        self._idle("reset")
        req = pb.ResetRequest(handle=self.handle, mask=[] if mask is None else [bool(m) for m in mask], packed=self.packed)
        if seed is not None:
            req.seed = int(seed)
        return call(self.conn.stub.Reset, req)

    def _actions(self, actions, envs: int) -> np.ndarray:
        a = np.ascontiguousarray(actions, dtype="<f4")
        if a.size != envs * self.act_len:
            raise ValueError(f"actions: expected {envs} envs x {self.act_len} components, got shape {np.shape(actions)}")
        return a.reshape(-1)

    def _ids(self, env_ids) -> np.ndarray:
        """The env ids as an int64 array, checked: whole numbers in range, each once."""
        a = np.asarray(env_ids).reshape(-1)
        if a.dtype.kind not in "iu":
            if a.dtype.kind != "f" or not np.all(np.isfinite(a) & (a == np.round(a))):
                raise ValueError(f"env_id = {env_ids!r}: allowed whole numbers 0 to {self.n - 1}")
        bad = (a < 0) | (a >= self.n)
        if bad.any():
            raise ValueError(f"env_id = {int(a[bad.argmax()])}: allowed 0 to {self.n - 1}")
        a = a.astype(np.int64, copy=False)
        if a.size and np.bincount(a, minlength=self.n).max() > 1:
            raise ValueError(f"env_id: {a.tolist()} repeats an env; each env at most once")
        return a

    def step(self, actions, env_ids=None):
        self._idle("step")
        ids = None if env_ids is None else self._ids(env_ids).tolist()
        a = self._actions(actions, self.n if ids is None else len(ids))
        req = pb.StepRequest(handle=self.handle, packed=self.packed, env_ids=ids or [])
        if self.packed:
            req.actions_packed = a.tobytes()
        else:
            req.actions.extend(a.tolist())
        if not self.asynchronous:
            return call(self.conn.stub.Step, req)
        # On the Session stream: one message each way, no call set up per step.
        return self._on_stream(lambda: self._stream().call("step", req))

    def _stream(self) -> Session:
        """The Session stream, opened on first use and after one was given up."""
        if self.session is None:
            self.session = Session(self.conn, decode=self.decode)
        return self.session

    def decoded(self, r: pb.StepResponse):
        """The Session's reader thread's `decode` of the recv answer `r`, or None."""
        return self.session.decoded(r) if self.session is not None else None

    def _on_stream(self, work):
        """`work()`, which uses the stream and this handle's bookkeeping of it. An
        interrupt in it (the Session gives its stream up when one comes while it
        waits) loses the stream and every env in flight on it: their answers cannot
        come back, and the next call opens a new stream. The server steps what was
        sent, as a recv would have found it."""
        return or_give_up(work, self._lose_stream)

    def _lose_stream(self):
        """Closes the stream and forgets every env in flight on it."""
        if self.session is not None:
            self.session.close()
            self.session = None
        self._sends.clear()
        self._flying[:] = False
        self._ahead.clear()
        self._unsent, self._carry, self._stale = None, None, 0

    def send(self, actions, env_ids=None):
        """Starts stepping `env_ids` (all when None); returns at once. The request
        travels with the next `recv` (one message, as EnvPool's loop sends a batch
        and then waits for the next), or alone when another send comes first or a
        recv is put ahead."""
        if not self.asynchronous:
            raise RuntimeError("send: this server has no asynchronous steps (its ServerInfo.features lacks async_steps)")
        sent = np.arange(self.n) if env_ids is None else self._ids(env_ids)
        if not sent.size:
            raise ValueError("env_id: no envs; allowed one or more")
        a = self._actions(actions, sent.size)
        busy = np.flatnonzero(self._flying[sent])
        if busy.size:
            i = int(sent[busy[0]])
            raise ValueError(f"env_id = {i}: env {i} is sent and not yet received; recv it before sending it again")
        self._on_stream(lambda: self._send(sent, a))

    def _send(self, sent: np.ndarray, a: np.ndarray):
        ids = sent.tolist()
        if self._unsent is not None:
            self._stream().send(self._unsent)
        self._unsent = pb.SendRequest(handle=self.handle, env_ids=ids, actions_packed=a.tobytes())
        self._sends.append(ids)
        self._flying[sent] = True
        if self._ahead:
            # Behind a recv put ahead, it goes now: with the recv after next when
            # enough envs are in flight for it, else alone.
            carry, self._carry = self._carry, None
            if carry is not None and self._free() >= carry:
                self._put_ahead(carry, self._unsent)
            else:
                self.session.send(self._unsent)
            self._unsent = None

    def _free(self) -> int:
        """Envs in flight that no recv put ahead will take."""
        return self.in_flight - sum(self._ahead)

    def _recv_request(self, batch_size: int, send=None) -> pb.RecvRequest:
        request = pb.RecvRequest(handle=self.handle, batch_size=batch_size, packed=True)
        if send is not None:
            request.send.CopyFrom(send)
        return request

    def _put_ahead(self, batch_size: int, send=None):
        self.session.put_ahead(self._recv_request(batch_size, send))
        self._ahead.append(batch_size)

    def recv(self, batch_size: int, ahead: int | None = None):
        """The next `batch_size` envs stepped (a StepResponse with `env_ids`). With
        `ahead`, recvs of `ahead` envs go on the stream before they are called for,
        so their answers travel while the caller computes: the next one at once
        when that many envs are in flight without the next send, and from then on
        each with the send after it (one message), for the recv after next. A recv
        put ahead is taken by a later `recv`, whose `batch_size` must be its. The
        server answers in order, from the oldest sends, so either way a recv
        returns the same envs."""
        if not 1 <= batch_size <= self.in_flight:
            raise ValueError(f"batch_size = {batch_size}: allowed 1 to {self.in_flight} (the envs sent and not yet received)")
        if self._ahead and not self._stale and batch_size != self._ahead[0]:
            raise ValueError(f"batch_size = {batch_size}: a recv of {self._ahead[0]} envs is already put ahead; allowed {self._ahead[0]}")
        return self._on_stream(lambda: self._recv(batch_size, ahead))

    def _recv(self, batch_size: int, ahead: int | None):
        try:
            r = self._answer(batch_size)
        except LoaderGymError as e:
            if e.failed_send_env_ids:
                # A send failed (bad actions, an env not reset): the server freed its
                # envs, so a recv put ahead may now ask for more than stay. It is the
                # oldest the server still steps, not always the oldest here: a recv
                # can hold an older send's envs stepped before it reached this one.
                failed = list(e.failed_send_env_ids)
                if failed in self._sends:
                    self._sends.remove(failed)
                self._flying[failed] = False
                self._stale = len(self._ahead)
            else:
                # The stream itself failed (the handle is gone, the server stops):
                # nothing sent on it will come back.
                self._lose_stream()
            self._carry = None
            raise
        k = len(r.env_ids)
        while k:
            front = self._sends[0]
            take = min(k, len(front))
            self._flying[front[:take]] = False
            del front[:take]
            k -= take
            if not front:
                self._sends.popleft()
        self._carry = None
        if ahead is not None:
            if not self._ahead and self._free() >= ahead:
                self._put_ahead(ahead)
            if self._ahead:
                self._carry = ahead
        return r

    def _answer(self, batch_size: int):
        """This recv's answer: the oldest recv put ahead's, else a recv's sent now."""
        while self._ahead:
            self._ahead.popleft()
            stale = self._stale > 0
            self._stale -= stale
            try:
                return self.session.take_ahead()
            except LoaderGymError as e:
                # Put before an older send failed, it asked for more envs than stayed
                # in flight, and the server refused it (any send it carried went):
                # the next recv put ahead, or a new one, answers instead.
                refused = e.code in (grpc.StatusCode.INVALID_ARGUMENT, grpc.StatusCode.FAILED_PRECONDITION)
                if not (stale and refused and not e.failed_send_env_ids):
                    raise
        request, self._unsent = self._recv_request(batch_size, self._unsent), None
        return self._stream().recv(request)

    def render(self, i: int, size: tuple[int, int]) -> np.ndarray:
        return frame(call(self.conn.stub.Render, pb.RenderRequest(handle=self.handle, env_index=i, width=size[0], height=size[1])))

    def close(self):
        if self.session is not None:
            self.session.close()
            self.session = None
        if self.conn is not None:
            if getattr(self, "handle", None) is not None:
                try:
                    call(self.conn.stub.Close, pb.CloseRequest(handle=self.handle))
                except Exception:  # noqa: BLE001
                    pass
            self.conn.close()
            self.conn = None


class LoaderGymVectorEnv(VectorEnv):
    """N envs in one server handle; autoreset "next_step" (Gymnasium's default) or
    "same_step". `render_mode="rgb_array"`: `render()` returns a tuple of each env's
    frame, as gymnasium's own vector envs do.

    Asynchronous steps, as EnvPool's: `async_reset()`, then `recv()` returns the next
    `batch_size` envs ready (`info["env_id"]` says which) and `send(actions, env_id)`
    starts stepping them, so the learner's inference on one batch overlaps the
    server's stepping of the others (`batch_size` below `num_envs`). `step` and
    `reset` are refused while envs are sent and not received."""

    metadata = {"render_modes": RENDER_MODES, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        machine: str = "st14",
        task: str = "dig",
        address: str | None = None,
        autoreset: str = "next_step",
        render_mode: str | None = None,
        render_size: tuple[int, int] = (480, 240),
        batch_size: int | None = None,
        **config,
    ):
        if batch_size is not None and (not isinstance(batch_size, int) or isinstance(batch_size, bool) or not 1 <= batch_size <= num_envs):
            raise ValueError(f"batch_size = {batch_size!r}: allowed a whole number from 1 to num_envs ({num_envs}), or None for num_envs")
        if autoreset not in ("next_step", "same_step"):
            raise ValueError(f"autoreset = {autoreset!r}: allowed next_step, same_step (use reset with a mask for disabled)")
        check_render_mode(render_mode)
        self.render_mode = render_mode
        self._render_size = size_pair(render_size)
        self._b = _Batch(type(self).__name__, num_envs, machine, task, address, autoreset, config)
        # A recv's answer decoded on the Session's reader thread: the arrays and infos
        # are ready when the policy returns (1.04-1.09x the EnvPool loop's env-steps
        # per second over 256 and 384 envs). A partial of a module function, so that
        # the reader thread holds no reference to this env.
        self._b.decode = functools.partial(_recv_result, obs_len=self._b.obs_len, act_len=self._b.act_len)
        self.num_envs = num_envs
        self.batch_size = num_envs if batch_size is None else batch_size
        # async_reset's observations not yet handed out by recv, and the last recv's envs.
        self._reset_left = None
        self._last_ids = np.arange(num_envs, dtype=np.int32)
        self.single_observation_space = box(self._b.spec.observations)
        self.single_action_space = box(self._b.spec.actions)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        mode = AutoresetMode.NEXT_STEP if autoreset == "next_step" else AutoresetMode.SAME_STEP
        self.metadata = {**type(self).metadata, "autoreset_mode": mode, "render_fps": round(1.0 / self._b.spec.control_period_s)}

    @property
    def spec_pb(self):
        """The server's EnvSpec of these envs: spaces, revision, overrides."""
        return self._b.spec

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if isinstance(seed, (list, tuple)):
            seed = seed[0]
        mask = None if options is None else options.get("reset_mask")
        r = self._b.reset(seed, mask)
        self._reset_left = None
        columns, _ = info_columns(r, self.num_envs)
        return reset_observations(r, self.num_envs, self._b.obs_len), info_arrays(r.info, self.num_envs, self._b.act_len, columns)

    def step(self, actions):
        return self._result(self._b.step(actions), self.num_envs)

    def _result(self, r, n: int):
        return step_result(r, n, self._b.obs_len, self._b.act_len)

    def async_reset(self, *, seed: int | None = None, options: dict | None = None):
        """Resets every env; the following `recv()`s return their first observations,
        `batch_size` envs at a time (EnvPool's `async_reset`)."""
        obs, info = self.reset(seed=seed, options=options)
        self._reset_left = (0, obs, info)

    def send(self, actions, env_id=None):
        """Starts stepping the envs `env_id` (the last `recv()`'s when None) with
        `actions` (one row per env) and returns at once."""
        ids = self._last_ids if env_id is None else env_id
        self._b.send(actions, ids)

    def recv(self):
        """The next `batch_size` envs ready (all that are in flight when fewer):
        (obs, rewards, terminated, truncated, infos), `infos["env_id"]` their ids,
        in the order they finished."""
        if self._reset_left is not None:
            start, obs, info = self._reset_left
            end = min(start + self.batch_size, self.num_envs)
            self._reset_left = None if end == self.num_envs else (end, obs, info)
            self._last_ids = np.arange(start, end, dtype=np.int32)
            k = end - start
            infos = {key: v[start:end] for key, v in info.items()}
            infos["env_id"] = self._last_ids
            return obs[start:end], np.zeros(k, dtype=np.float32), np.zeros(k, dtype=bool), np.zeros(k, dtype=bool), infos
        if not self._b.in_flight:
            raise RuntimeError("recv: no envs are sent and not yet received; call async_reset() or send() first")
        r = self._b.recv(min(self.batch_size, self._b.in_flight), ahead=self.batch_size)
        n = len(r.env_ids)
        # Mostly decoded already, on the Session's reader thread while the policy ran.
        got = self._b.decoded(r)
        obs, rewards, terminated, truncated, infos = got if got is not None else self._result(r, n)
        self._last_ids = np.array(r.env_ids, dtype=np.int32)
        infos["env_id"] = self._last_ids
        return obs, rewards, terminated, truncated, infos

    def render(self):
        if self.render_mode is None:
            return None
        return tuple(self._b.render(i, self._render_size) for i in range(self.num_envs))

    def close_extras(self, **kwargs):
        self._b.close()


def step_result(r, n: int, obs_len: int, act_len: int):
    """(obs, rewards, terminated, truncated, infos) of a step or recv response over
    n envs, in the vector env's layout."""
    obs, rewards, terminated, truncated, has_final, final = step_arrays(r, n, obs_len)
    columns, final_columns = info_columns(r, n)
    infos = info_arrays(r.info, n, act_len, columns)
    if final_columns is not None and has_final.any():
        infos["final_obs"] = np.array([final[i] if has_final[i] else None for i in range(n)], dtype=object)
        ended = np.flatnonzero(has_final)
        final_infos = np.full(n, None, dtype=object)
        for i, d in zip(ended, info_dicts(r.final_info, n, act_len, final_columns, ended)):
            final_infos[i] = d
        infos["final_info"] = final_infos
        infos["_final_obs"] = has_final.copy()
    return obs, rewards, terminated, truncated, infos


def _recv_result(r, obs_len: int, act_len: int):
    """`step_result` of a recv's answer (its envs are its `env_ids`)."""
    return step_result(r, len(r.env_ids), obs_len, act_len)
