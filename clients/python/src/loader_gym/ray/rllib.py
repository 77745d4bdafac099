"""RLlib's env creator: each env runner's envs as one batched handle on its node's
server.

    loader_gym.ray.register_rllib()                     # registers "loader_gym"
    config = (PPOConfig()
        .environment("loader_gym", env_config={"env_id": "LoaderGym/ST14-Dig-v6"})
        .env_runners(num_env_runners=2, num_envs_per_env_runner=8,
                     gym_env_vectorize_mode="vector_entry_point")
        .debugging(seed=0))

`env_config`: `env_id`, a registered loader-gym id (default the latest ST14 dig id, LoaderGym/ST14-Dig-v6), and
any keyword the id's envs take (overriding the id's own). With
`gym_env_vectorize_mode="vector_entry_point"` RLlib hands the creator
`num_envs_per_env_runner` and the creator returns one `LoaderGymVectorEnv` (one
server handle, stepped as a batch). Without it RLlib builds single envs one by one
(one handle each), which works but steps one env per call.

Seeds: RLlib resets an env runner's envs with `config.seed + worker_index` (plus a
million on evaluation runners). `SeedByRunner` folds that and the env's index into
distinct seeds, env i of a runner getting `(config.seed + worker_index) * num_envs
+ i`, so no two runners dig the same piles and a run with a seed is reproducible.
Without a seed the first reset draws one from the OS's entropy (distinct, not
reproducible), as gymnasium's envs do.

The gymnasium form also works where a creator cannot be registered:
`config.environment("loader_gym.ray.rllib:LoaderGym-v0", env_config={...})`.

A server that dies is replaced by its node's actor; with RLlib's
`fault_tolerance(restart_failed_sub_environments=True)` the runner recreates its
envs (this creator looks the node's server up again), and without it the env
runner is restarted (`restart_failed_env_runners`, on by default)."""

from __future__ import annotations

import secrets

import gymnasium as gym
from gymnasium.vector import VectorWrapper

from ..connection import REVISION
from ..env import LoaderGymEnv
from ..vector import LoaderGymVectorEnv
from .servers import node_address

#: The name `register_rllib` registers the creator under.
ENV_NAME = "loader_gym"
DEFAULT_ID = f"LoaderGym/ST14-Dig-v{REVISION}"


class SeedByRunner(VectorWrapper):
    """Resets env i with `seed * num_envs + i` (RLlib's seed is `config.seed +
    worker_index`), so the runners' envs dig distinct seeds; a first reset without a
    seed draws one from the OS's entropy."""

    def __init__(self, env):
        super().__init__(env)
        self._seeded = False

    def reset(self, *, seed=None, options=None):
        if isinstance(seed, (list, tuple)):
            seed = seed[0]
        if seed is None and not self._seeded:
            seed = secrets.randbits(31)
        if seed is not None:
            if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
                raise ValueError(f"seed = {seed!r}: allowed a whole number from 0, or None")
            self._seeded = True
            seed = seed * self.num_envs
        return self.env.reset(seed=seed, options=options)


def _split(env_config: dict) -> tuple[int | None, dict]:
    """RLlib's `num_envs` (None without it) and the envs' keywords: the id's own,
    overridden by the rest of `env_config`."""
    config = dict(env_config)
    num_envs = config.pop("num_envs", None)
    env_id = config.pop("env_id", DEFAULT_ID)
    try:
        spec = gym.spec(env_id)
    except gym.error.Error:
        raise ValueError(f"env_config['env_id'] = {env_id!r}: allowed a registered loader-gym id, such as {DEFAULT_ID}") from None
    if not str(spec.entry_point).startswith("loader_gym."):
        raise ValueError(f"env_config['env_id'] = {env_id!r}: allowed a loader-gym id (LoaderGym/...), not {spec.entry_point}")
    if "address" in config:
        raise ValueError("env_config['address']: not allowed; the env runner uses its own node's server")
    return num_envs, {**spec.kwargs, **config}


def make_env(env_config: dict):
    """RLlib's env creator. With `num_envs` in the config (RLlib's vector entry point):
    a `LoaderGymVectorEnv` of that many envs under one handle on this node's server,
    seeded by `SeedByRunner`; without it, one `LoaderGymEnv` there."""
    num_envs, kwargs = _split(env_config)
    address = node_address()
    if num_envs is None:
        return LoaderGymEnv(address=address, **kwargs)
    return SeedByRunner(LoaderGymVectorEnv(num_envs=int(num_envs), address=address, **kwargs))


def register_rllib(name: str = ENV_NAME) -> str:
    """Registers `make_env` with Ray's registry under `name`; returns the name."""
    from ray.tune.registry import register_env

    register_env(name, make_env)
    return name


# The gymnasium form: "loader_gym.ray.rllib:LoaderGym-v0", for RLlib's string ids.
def _entry_point(**config):
    return make_env(config)


def _vector_entry_point(num_envs: int, **config):
    return make_env({**config, "num_envs": num_envs})


gym.register("LoaderGym-v0", entry_point=_entry_point, vector_entry_point=_vector_entry_point)
