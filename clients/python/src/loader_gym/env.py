"""A Gymnasium env over one server env."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from loadergym.v3 import loadergym_pb2 as pb

from .connection import Connection, call, require_revision
from .session import Session
from .spaces import box, check_keywords, env_config, info_dict

RENDER_MODES = ["rgb_array"]


def check_render_mode(render_mode):
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise ValueError(f"render_mode = {render_mode!r}: allowed None, {', '.join(map(repr, RENDER_MODES))}")


def size_pair(size) -> tuple[int, int]:
    """(width, height) in pixels, each 32 to 2048 (the server checks the range)."""
    try:
        w, h = (int(v) for v in size)
    except (TypeError, ValueError):
        raise TypeError(f"render_size = {size!r}: allowed a (width, height) pair of whole numbers of pixels") from None
    return w, h


def frame(response) -> np.ndarray:
    """A Render response as an H x W x 3 uint8 array."""
    return np.frombuffer(response.rgb, dtype=np.uint8).reshape(response.height, response.width, 3).copy()


class LoaderGymEnv(gym.Env):
    """A loader digging a rock pile, simulated by a loader-gym server.

    `address=None` starts a local server and stops it on close. A remote server may
    want `token=` (or $LOADER_GYM_TOKEN) and `tls_roots=` (the PEM file of the CA
    that signed its certificate). `render_mode="rgb_array"` makes `render()` return
    the server's side view of the dig (`render_size` pixels, default 480 x 240).
    Other keyword arguments are EnvConfig fields (see
    proto/loadergym/v3/loadergym.proto; `revision` and the RevisionOverrides
    fields among them); an unknown one raises TypeError before any
    server is started.
    """

    metadata = {"render_modes": RENDER_MODES, "render_fps": 20}

    def __init__(
        self,
        machine: str = "st14",
        task: str = "dig",
        address: str | None = None,
        token: str | None = None,
        tls_roots: str | None = None,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (480, 240),
        **config,
    ):
        self._conn = None
        self._session = None
        check_keywords(type(self).__name__, config)
        check_render_mode(render_mode)
        self.render_mode = render_mode
        self._render_size = size_pair(render_size)
        cfg = env_config(machine, task, autoreset="disabled", **config)
        self._conn = Connection(address, token=token, tls_roots=tls_roots)
        try:
            require_revision(self._conn, cfg.revision)
            made = call(self._conn.stub.CreateEnvs, pb.CreateEnvsRequest(config=cfg, num_envs=1))
        except BaseException:
            self.close()
            raise
        self._handle = made.handle
        self.spec_pb = made.spec
        self.observation_space = box(made.spec.observations)
        self.action_space = box(made.spec.actions)
        self.observation_names = [c.name for c in made.spec.observations]
        self._action_len = len(made.spec.actions)
        # One frame per control step, played in real time.
        self.metadata = {**type(self).metadata, "render_fps": round(1.0 / made.spec.control_period_s)}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        req = pb.ResetRequest(handle=self._handle)
        if seed is not None:
            req.seed = int(seed)
        r = call(self._conn.stub.Reset, req)
        return np.array(r.observations, dtype=np.float32), info_dict(r.info, 0, self._action_len)

    def step(self, action):
        a = np.asarray(action, dtype=np.float32).reshape(-1)
        req = pb.StepRequest(handle=self._handle, actions=a.tolist())
        if "async_steps" in getattr(self._conn.info, "features", ()):
            # On a Session stream: one message each way, no call set up per step.
            # An interrupt while it waits gives the stream up (`Session._whole`); the
            # next step opens another.
            if self._session is None or self._session.closed:
                self._session = Session(self._conn)
            r = self._session.call("step", req)
        else:
            r = call(self._conn.stub.Step, req)
        obs = np.array(r.observations, dtype=np.float32)
        return obs, float(r.rewards[0]), bool(r.terminated[0]), bool(r.truncated[0]), info_dict(r.info, 0, self._action_len)

    def render(self):
        """The side view as an H x W x 3 uint8 array ("rgb_array"); None without a render mode."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; make the env with render_mode='rgb_array'")
            return None
        w, h = self._render_size
        return frame(call(self._conn.stub.Render, pb.RenderRequest(handle=self._handle, env_index=0, width=w, height=h)))

    def close(self):
        if getattr(self, "_session", None) is not None:
            self._session.close()
            self._session = None
        if self._conn is not None:
            if getattr(self, "_handle", None) is not None:
                try:
                    call(self._conn.stub.Close, pb.CloseRequest(handle=self._handle))
                except Exception:  # noqa: BLE001 - closing must not fail twice
                    pass
            self._conn.close()
            self._conn = None
        super().close()
