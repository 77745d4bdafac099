"""loader-gym: Gymnasium environments for autonomous bucket loading over gRPC.

`gymnasium.make("LoaderGym/ST14-Dig-v1")` starts a local `loader-gym serve` (found
through $LOADER_GYM_BIN, the PATH or a cargo target directory) unless `address=`
is given.
"""

from gymnasium.envs.registration import register

from .connection import Connection, LoaderGymError, ProtocolMismatch, ServerNotFound, ServerUnavailable
from .env import LoaderGymEnv
from .tune import evaluate
from .vector import LoaderGymVectorEnv, SB3VecEnv

for _machine, _name in (("st14", "ST14"), ("r520s", "R520S")):
    for _task, _tname in (("dig", "Dig"), ("full", "Full")):
        register(id=f"LoaderGym/{_name}-{_tname}-v1", entry_point="loader_gym.env:LoaderGymEnv", kwargs={"machine": _machine, "task": _task})
        # The same on the rigid-fragment pile (rapier3d; about 3x real time per env).
        register(
            id=f"LoaderGym/{_name}-Rocks-{_tname}-v1",
            entry_point="loader_gym.env:LoaderGymEnv",
            kwargs={"machine": _machine, "task": _task, "pile_model": "rocks"},
        )

__all__ = ["Connection", "LoaderGymEnv", "LoaderGymVectorEnv", "SB3VecEnv", "LoaderGymError", "ProtocolMismatch", "ServerNotFound", "ServerUnavailable", "evaluate"]
