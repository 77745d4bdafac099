"""loader-gym: Gymnasium environments for autonomous bucket loading over gRPC.

`gymnasium.make("LoaderGym/ST14-Dig-v6")` starts a local `loader-gym serve` (the
binary built into this package, or $LOADER_GYM_BIN, the PATH or a cargo target
directory) unless `address=` is given; `gymnasium.make_vec(id, n)` puts n envs in
one server handle.

The ids: `LoaderGym/{ST14,R520S}-[Rocks-]{Dig,Full}-vN`, N the env revision (the
same number for every family). The latest is `REVISION`; older revisions stay
registered, bit for bit, and gymnasium warns that they are out of date. What each
revision changed: docs/revisions.md (the server's revision table, also in
`Connection().info.revisions`).
"""

from gymnasium.envs.registration import register

from .compare import ComparisonError, compare, protocol
from .connection import REVISION, Connection, LoaderGymError, ProtocolMismatch, ServerNotFound, ServerUnavailable
from .env import LoaderGymEnv
from .tune import evaluate, score
from .sb3 import SB3VecEnv
from .vector import LoaderGymVectorEnv


#: Deprecated aliases of `revision=N` (they used to spread each revision's knobs).
V2, V3, V4, V5, V6 = ({"revision": n} for n in range(2, 7))

for _machine, _name in (("st14", "ST14"), ("r520s", "R520S")):
    for _task, _tname in (("dig", "Dig"), ("full", "Full")):
        for _pile, _pname in (("reduced", ""), ("rocks", "Rocks-")):
            # The rock-pile ids: rigid fragments in rapier3d, slower by the bodies.
            kwargs = {"machine": _machine, "task": _task, **({"pile_model": "rocks"} if _pile == "rocks" else {})}
            for _revision in range(1, REVISION + 1):
                register(
                    id=f"LoaderGym/{_name}-{_pname}{_tname}-v{_revision}",
                    entry_point="loader_gym.env:LoaderGymEnv",
                    vector_entry_point="loader_gym.vector:LoaderGymVectorEnv",
                    kwargs={**kwargs, "revision": _revision},
                )

__all__ = ["ComparisonError", "compare", "protocol", "Connection", "LoaderGymEnv", "LoaderGymVectorEnv", "SB3VecEnv", "LoaderGymError", "ProtocolMismatch", "ServerNotFound", "ServerUnavailable", "REVISION", "V2", "V3", "V4", "V5", "V6", "evaluate", "score"]
