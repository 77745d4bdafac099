"""A Gymnasium vector env backed by one batched server handle, and a
stable-baselines3-compatible VecEnv adapter (same-step reset, terminal_observation)."""

from __future__ import annotations

import time

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from loadergym.v2 import loadergym_pb2 as pb

from .connection import Connection, call
from .spaces import box, env_config, info_arrays, info_dict


class _Batch:
    def __init__(self, num_envs: int, machine: str, task: str, address: str | None, autoreset: str, config: dict):
        self.conn = Connection(address, token=config.pop("token", None), tls_roots=config.pop("tls_roots", None))
        cfg = env_config(machine, task, autoreset=autoreset, **config)
        made = call(self.conn.stub.CreateEnvs, pb.CreateEnvsRequest(config=cfg, num_envs=num_envs))
        self.handle, self.spec = made.handle, made.spec
        self.n, self.obs_len, self.act_len = num_envs, len(made.spec.observations), len(made.spec.actions)

    def reset(self, seed=None, mask=None):
        req = pb.ResetRequest(handle=self.handle, mask=[] if mask is None else [bool(m) for m in mask])
        if seed is not None:
            req.seed = int(seed)
        return call(self.conn.stub.Reset, req)

    def step(self, actions):
        a = np.asarray(actions, dtype=np.float32).reshape(-1)
        return call(self.conn.stub.Step, pb.StepRequest(handle=self.handle, actions=a.tolist()))

    def obs(self, flat):
        return np.array(flat, dtype=np.float32).reshape(self.n, self.obs_len)

    def close(self):
        if self.conn is not None:
            try:
                call(self.conn.stub.Close, pb.CloseRequest(handle=self.handle))
            except Exception:  # noqa: BLE001
                pass
            self.conn.close()
            self.conn = None


class LoaderGymVectorEnv(VectorEnv):
    """N envs in one server handle; autoreset "next_step" (Gymnasium's default) or "same_step"."""

    def __init__(self, num_envs: int, machine: str = "st14", task: str = "dig", address: str | None = None, autoreset: str = "next_step", **config):
        if autoreset not in ("next_step", "same_step"):
            raise ValueError(f"autoreset = {autoreset!r}: allowed next_step, same_step (use reset with a mask for disabled)")
        self._b = _Batch(num_envs, machine, task, address, autoreset, config)
        self.num_envs = num_envs
        self.single_observation_space = box(self._b.spec.observations)
        self.single_action_space = box(self._b.spec.actions)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP if autoreset == "next_step" else AutoresetMode.SAME_STEP}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if isinstance(seed, (list, tuple)):
            seed = seed[0]
        mask = None if options is None else options.get("reset_mask")
        r = self._b.reset(seed, mask)
        return self._b.obs(r.observations), info_arrays(r.info, self.num_envs, self._b.act_len)

    def step(self, actions):
        r = self._b.step(actions)
        infos = info_arrays(r.info, self.num_envs, self._b.act_len)
        if r.HasField("final_info") and any(r.has_final):
            final = self._b.obs(r.final_observations)
            infos["final_obs"] = np.array([final[i] if r.has_final[i] else None for i in range(self.num_envs)], dtype=object)
            infos["final_info"] = np.array([info_dict(r.final_info, i, self._b.act_len) if r.has_final[i] else None for i in range(self.num_envs)], dtype=object)
            infos["_final_obs"] = np.array(r.has_final, dtype=bool)
        return self._b.obs(r.observations), np.array(r.rewards, dtype=np.float32), np.array(r.terminated, dtype=bool), np.array(r.truncated, dtype=bool), infos

    def close_extras(self, **kwargs):
        self._b.close()


try:  # Subclass stable-baselines3's VecEnv when it is installed.
    from stable_baselines3.common.vec_env import VecEnv as _SB3Base
except ImportError:  # pragma: no cover - SB3 is optional

    class _SB3Base:
        def __init__(self, num_envs, observation_space, action_space):
            self.num_envs, self.observation_space, self.action_space = num_envs, observation_space, action_space

        def step(self, actions):
            self.step_async(actions)
            return self.step_wait()


class SB3VecEnv(_SB3Base):
    """stable-baselines3 VecEnv semantics: done = terminated or truncated, the env
    resets in the same step, and info["terminal_observation"] is the true last one."""

    def __init__(self, num_envs: int, machine: str = "st14", task: str = "dig", address: str | None = None, seed: int = 0, **config):
        self._b = _Batch(num_envs, machine, task, address, "same_step", config)
        super().__init__(num_envs, box(self._b.spec.observations), box(self._b.spec.actions))
        self._seed = seed
        self._actions = None
        self._returns = np.zeros(num_envs)
        self._lengths = np.zeros(num_envs, dtype=np.int64)
        self._t0 = time.time()

    def reset(self):
        r = self._b.reset(self._seed)
        self._returns[:] = 0.0
        self._lengths[:] = 0
        return self._b.obs(r.observations)

    def step_async(self, actions):
        self._actions = actions

    def step_wait(self):
        r = self._b.step(self._actions)
        obs = self._b.obs(r.observations)
        final = self._b.obs(r.final_observations) if any(r.has_final) else None
        self._returns += np.array(r.rewards)
        self._lengths += 1
        infos = []
        for i in range(self.num_envs):
            if r.has_final[i]:
                info = info_dict(r.final_info, i, self._b.act_len)
                info["terminal_observation"] = final[i]
                info["TimeLimit.truncated"] = bool(r.truncated[i]) and not bool(r.terminated[i])
                # What SB3's Monitor would report, for its episode statistics.
                info["episode"] = {"r": float(self._returns[i]), "l": int(self._lengths[i]), "t": round(time.time() - self._t0, 6)}
                self._returns[i], self._lengths[i] = 0.0, 0
            else:
                info = info_dict(r.info, i, self._b.act_len)
            infos.append(info)
        dones = np.array(r.terminated, dtype=bool) | np.array(r.truncated, dtype=bool)
        return obs, np.array(r.rewards, dtype=np.float32), dones, infos

    def close(self):
        self._b.close()

    def seed(self, seed=None):
        self._seed = 0 if seed is None else int(seed)
        return [self._seed + i for i in range(self.num_envs)]

    def get_attr(self, attr_name, indices=None):
        return [getattr(self, attr_name, None)] * self.num_envs

    def set_attr(self, attr_name, value, indices=None):
        setattr(self, attr_name, value)

    def env_method(self, method_name, *args, indices=None, **kwargs):
        raise NotImplementedError(f"env_method({method_name!r}): server envs have no Python methods")

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * self.num_envs
