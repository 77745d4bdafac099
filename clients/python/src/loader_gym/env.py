"""A Gymnasium env over one server env."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from loadergym.v2 import loadergym_pb2 as pb

from .connection import Connection, call
from .spaces import box, env_config, info_dict


class LoaderGymEnv(gym.Env):
    """A loader digging a rock pile, simulated by a loader-gym server.

    `address=None` starts a local server and stops it on close. A remote server may
    want `token=` (or $LOADER_GYM_TOKEN) and `tls_roots=` (the PEM file of the CA
    that signed its certificate). Other keyword arguments are EnvConfig fields (see
    proto/loadergym/v2/loadergym.proto).
    """

    metadata = {"render_modes": []}

    def __init__(self, machine: str = "st14", task: str = "dig", address: str | None = None, token: str | None = None, tls_roots: str | None = None, **config):
        self._conn = None
        self._conn = Connection(address, token=token, tls_roots=tls_roots)
        cfg = env_config(machine, task, autoreset="disabled", **config)
        made = call(self._conn.stub.CreateEnvs, pb.CreateEnvsRequest(config=cfg, num_envs=1))
        self._handle = made.handle
        self.spec_pb = made.spec
        self.observation_space = box(made.spec.observations)
        self.action_space = box(made.spec.actions)
        self.observation_names = [c.name for c in made.spec.observations]
        self._action_len = len(made.spec.actions)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        req = pb.ResetRequest(handle=self._handle)
        if seed is not None:
            req.seed = int(seed)
        r = call(self._conn.stub.Reset, req)
        return np.array(r.observations, dtype=np.float32), info_dict(r.info, 0, self._action_len)

    def step(self, action):
        a = np.asarray(action, dtype=np.float32).reshape(-1)
        r = call(self._conn.stub.Step, pb.StepRequest(handle=self._handle, actions=a.tolist()))
        obs = np.array(r.observations, dtype=np.float32)
        return obs, float(r.rewards[0]), bool(r.terminated[0]), bool(r.truncated[0]), info_dict(r.info, 0, self._action_len)

    def close(self):
        if self._conn is not None:
            try:
                call(self._conn.stub.Close, pb.CloseRequest(handle=self._handle))
            except Exception:  # noqa: BLE001 - closing must not fail twice
                pass
            self._conn.close()
            self._conn = None
        super().close()
