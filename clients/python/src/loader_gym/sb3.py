"""A stable-baselines3 VecEnv over one batched server handle: same-step reset,
`terminal_observation`, Monitor-style episode statistics, and `step_async` that
sends while `step_wait` receives (one message each way)."""

from __future__ import annotations

import time

import numpy as np

from .env import RENDER_MODES, check_render_mode, size_pair
from .session import reset_observations, step_arrays
from .spaces import box, info_columns, info_dicts
from .vector import _Batch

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

    @property
    def spec_pb(self):
        """The server's EnvSpec of these envs: spaces, revision, overrides."""
        return self._b.spec

    def reset(self):
        r = self._b.reset(self._seed)
        self._returns[:] = 0.0
        self._lengths[:] = 0
        return reset_observations(r, self.num_envs, self._b.obs_len)

    def step_async(self, actions):
        # Sent now, transmitted with step_wait's recv (one message each way).
        if self._b.asynchronous:
            self._b.send(actions)
        else:
            self._actions = actions

    def step_wait(self):
        r = self._b.recv(self.num_envs) if self._b.asynchronous else self._b.step(self._actions)
        obs, rewards, terminated, truncated, has_final, final = step_arrays(r, self.num_envs, self._b.obs_len)
        self._returns += rewards
        self._lengths += 1
        columns, final_columns = info_columns(r, self.num_envs)
        # An env that ended reports its final info (this step's is the reset's).
        infos = info_dicts(r.info, self.num_envs, self._b.act_len, columns)
        ended = np.flatnonzero(has_final)
        for i, info in zip(ended, info_dicts(r.final_info, self.num_envs, self._b.act_len, final_columns, ended) if len(ended) else ()):
            info["terminal_observation"] = final[i]
            info["TimeLimit.truncated"] = bool(truncated[i]) and not bool(terminated[i])
            # What SB3's Monitor would report, for its episode statistics.
            info["episode"] = {"r": float(self._returns[i]), "l": int(self._lengths[i]), "t": round(time.time() - self._t0, 6)}
            self._returns[i], self._lengths[i] = 0.0, 0
            infos[i] = info
        return obs, rewards, terminated | truncated, infos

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
