"""A Gymnasium vector env backed by one batched server handle (also the ids' vector
entry point, so `gymnasium.make_vec(id)` uses it), and a stable-baselines3 VecEnv
adapter (same-step reset, terminal_observation, Monitor-style episode statistics)."""

from __future__ import annotations

import time

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from loadergym.v2 import loadergym_pb2 as pb

from .connection import Connection, call
from .env import RENDER_MODES, check_render_mode, frame, size_pair
from .spaces import box, check_keywords, env_config, info_arrays, info_dict


class _Batch:
    """One server handle of `num_envs` envs; the config is checked before any server starts."""

    def __init__(self, owner: str, num_envs: int, machine: str, task: str, address: str | None, autoreset: str, config: dict):
        self.conn = None
        token, tls_roots = config.pop("token", None), config.pop("tls_roots", None)
        check_keywords(owner, config)
        if not isinstance(num_envs, int) or isinstance(num_envs, bool) or num_envs < 1:
            raise ValueError(f"num_envs = {num_envs!r}: allowed a whole number from 1")
        cfg = env_config(machine, task, autoreset=autoreset, **config)
        self.conn = Connection(address, token=token, tls_roots=tls_roots)
        try:
            made = call(self.conn.stub.CreateEnvs, pb.CreateEnvsRequest(config=cfg, num_envs=num_envs))
        except BaseException:
            self.close()
            raise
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

    def render(self, i: int, size: tuple[int, int]) -> np.ndarray:
        return frame(call(self.conn.stub.Render, pb.RenderRequest(handle=self.handle, env_index=i, width=size[0], height=size[1])))

    def obs(self, flat):
        return np.array(flat, dtype=np.float32).reshape(self.n, self.obs_len)

    def close(self):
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
    frame, as gymnasium's own vector envs do."""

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
        **config,
    ):
        if autoreset not in ("next_step", "same_step"):
            raise ValueError(f"autoreset = {autoreset!r}: allowed next_step, same_step (use reset with a mask for disabled)")
        check_render_mode(render_mode)
        self.render_mode = render_mode
        self._render_size = size_pair(render_size)
        self._b = _Batch(type(self).__name__, num_envs, machine, task, address, autoreset, config)
        self.num_envs = num_envs
        self.single_observation_space = box(self._b.spec.observations)
        self.single_action_space = box(self._b.spec.actions)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        mode = AutoresetMode.NEXT_STEP if autoreset == "next_step" else AutoresetMode.SAME_STEP
        self.metadata = {**type(self).metadata, "autoreset_mode": mode, "render_fps": round(1.0 / self._b.spec.control_period_s)}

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

    def render(self):
        if self.render_mode is None:
            return None
        return tuple(self._b.render(i, self._render_size) for i in range(self.num_envs))

    def close_extras(self, **kwargs):
        self._b.close()


try:  # Subclass stable-baselines3's VecEnv when it is installed.
    from stable_baselines3.common.vec_env import VecEnv as _SB3Base
except ImportError:  # pragma: no cover - SB3 is optional

    class _SB3Base:
        def __init__(self, num_envs, observation_space, action_space):
            self.num_envs, self.observation_space, self.action_space = num_envs, observation_space, action_space
            self.render_mode = self.get_attr("render_mode")[0]

        def step(self, actions):
            self.step_async(actions)
            return self.step_wait()

        def _get_indices(self, indices):
            if indices is None:
                return range(self.num_envs)
            return [indices] if isinstance(indices, int) else indices


class SubEnv:
    """What SB3's `get_attr`, `set_attr` and `env_method` reach for one env of the
    batch: its spaces, render mode and metadata, `render()`, and any attribute set
    on it. Server envs have no other Python methods."""

    def __init__(self, batch: _Batch, index: int, observation_space, action_space, render_mode, render_size, metadata):
        self._batch, self._index, self._size = batch, index, render_size
        self.observation_space, self.action_space = observation_space, action_space
        self.render_mode, self.metadata = render_mode, metadata

    def render(self):
        return None if self.render_mode is None else self._batch.render(self._index, self._size)

    def get_wrapper_attr(self, name: str):
        return getattr(self, name)


def _monitor_classes():
    """Wrappers whose statistics this adapter's infos stand in for."""
    out = []
    try:
        from stable_baselines3.common.monitor import Monitor

        out.append(Monitor)
    except ImportError:  # pragma: no cover - SB3 is optional
        pass
    from gymnasium.wrappers import RecordEpisodeStatistics

    out.append(RecordEpisodeStatistics)
    return out


class SB3VecEnv(_SB3Base):
    """stable-baselines3 VecEnv semantics: done = terminated or truncated, the env
    resets in the same step, info["terminal_observation"] is the true last one, and
    info["episode"] carries what SB3's Monitor would (so `env_is_wrapped(Monitor)` is
    true and `evaluate_policy` counts episodes as a Monitor-wrapped env's)."""

    def __init__(
        self,
        num_envs: int,
        machine: str = "st14",
        task: str = "dig",
        address: str | None = None,
        seed: int = 0,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (480, 240),
        **config,
    ):
        check_render_mode(render_mode)
        size = size_pair(render_size)
        self._b = _Batch(type(self).__name__, num_envs, machine, task, address, "same_step", config)
        obs_space, act_space = box(self._b.spec.observations), box(self._b.spec.actions)
        meta = {"render_modes": RENDER_MODES, "render_fps": round(1.0 / self._b.spec.control_period_s)}
        self.envs = [SubEnv(self._b, i, obs_space, act_space, render_mode, size, meta) for i in range(num_envs)]
        super().__init__(num_envs, obs_space, act_space)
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

    def _selected(self, indices):
        return [self.envs[i] for i in self._get_indices(indices)]

    def get_attr(self, attr_name, indices=None):
        return [getattr(e, attr_name) for e in self._selected(indices)]

    def set_attr(self, attr_name, value, indices=None):
        for e in self._selected(indices):
            setattr(e, attr_name, value)

    def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
        out = []
        for e in self._selected(indices):
            method = getattr(e, method_name, None)
            if not callable(method):
                raise AttributeError(f"env_method({method_name!r}): a loader-gym server env has no such method; it has render and get_wrapper_attr")
            out.append(method(*method_args, **method_kwargs))
        return out

    def env_is_wrapped(self, wrapper_class, indices=None):
        # Each env behaves as wrapped in SB3's Monitor (and gymnasium's episode
        # statistics): the adapter fills info["episode"] as they would.
        wrapped = any(issubclass(m, wrapper_class) for m in _monitor_classes())
        return [wrapped for _ in self._get_indices(indices)]

    def get_images(self):
        return [e.render() for e in self.envs]
