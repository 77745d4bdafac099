"""loader-gym: Gymnasium environments for autonomous bucket loading over gRPC.

`gymnasium.make("LoaderGym/ST14-Dig-v5")` starts a local `loader-gym serve` (the
binary built into this package, or $LOADER_GYM_BIN, the PATH or a cargo target
directory) unless `address=` is given; `gymnasium.make_vec(id, n)` puts n envs in
one server handle.

Version history of the ids:
- v6, the R520S's reduced-pile ids only (`LoaderGym/R520S-{Dig,Full}-v6`): v5's
  settings, and a physics step of 4 ms for the R520S's 2 ms (`physics_step_s=0.004`),
  with free-air steps of 2 (`free_air_steps=2`: 8 ms, as v5's 4 x 2 ms, within its
  107 Hz pressure sensors' period). R520S episodes under the ALC step 1.76x as
  fast. Over 1,000 seeds per ALC policy (`episode/examples/dt_check.rs`), against
  the same seeds at 1 ms every step: success within 0.8 points, mean dig time
  within 0.9 %, work and payload within 0.6 %, as close as v5's plant (1.3 points,
  1.1 %, 0.4 %). Seed by seed the R520S's digs are sensitive: 3.4-4.5 % of seeds
  succeed under v5 and fail under v6 or the other way (2.4-4.0 % between 2 ms and
  1 ms every step; the ST14's 0-0.2 %). Spaces and rewards as v5. The ST14's ids
  (5 ms already) and the rock-pile ids (whose cost is their fragments', and which
  were not checked at another step: a pile with bodies refuses `physics_step_s`)
  stay at v5.
- v5: v4's settings, and the supply's pressure found by Newton's method from the
  last step's pressure (`pressure_solve="newton"`), where v4's bracketed search
  took about ten evaluations of the cylinders' flows from scratch. Both find the
  pressure to under 1 Pa, so trajectories agree to that tolerance, not to the bit:
  the ALC's mean dig time, work and payload over seeds 1-64 are equal to six
  digits. R520S episodes under the ALC step 1.3x as fast; spaces and rewards as v4.
- v4: v3's settings, and free-air steps of 4 (`free_air_steps=4`): while nothing
  touches the bucket (the approach, the lift, the weighing) the plant integrates
  four physics steps as one, so the dig task steps 1.2-1.5x as fast; the ALC's
  mean dig time, work and payload over seeds 1-64 move by up to 1.2 %, within the
  plant's own step error. Every step of the dig itself is a physics step as before;
  spaces and rewards as v3.
- v3: v2's settings, and the env's ALC (which weighs the load after the agent's
  breakout, and gives `info["baseline_action"]`) allows 30 s to reach a pose
  (`alc_pose_timeout_s=30`, the controller presets' value): v2's 15 s timed out a
  loaded ST14's approach to the weighing pose (14.8-15.0 s) and failed digs the
  field would have weighed. Dynamics, spaces and rewards otherwise as v2.
- v2: observations scaled onto [-1, 1] by the spec's bounds (`observation_scaling=
  "scaled"`), and the payload reward paid as material is captured, settled at the
  end so every episode's return is v1's (`payload_reward_as_captured=True`);
  dynamics and actions as v1.
- v1: the fidelity round's plant (per-episode variability by source); raw SI
  observations.
- v0: retired (the plant before the fidelity round).
"""

from gymnasium.envs.registration import register

from .compare import ComparisonError, compare, protocol
from .connection import Connection, LoaderGymError, ProtocolMismatch, ServerNotFound, ServerUnavailable
from .env import LoaderGymEnv
from .tune import evaluate, score
from .sb3 import SB3VecEnv
from .vector import LoaderGymVectorEnv

#: The current version of every id but the R520S's reduced-pile ids, which are at 6 (`V6`).
VERSION = 5

#: What the v2 ids set over v1: what a learner with no tuning needs to learn.
V2 = {"observation_scaling": "scaled", "payload_reward_as_captured": True}

#: What the v3 ids set: v2's, and the ALC's time to reach a pose at the presets' 30 s.
V3 = {**V2, "alc_pose_timeout_s": 30.0}

#: What the v4 ids set: v3's, and four physics steps as one while nothing touches the bucket.
V4 = {**V3, "free_air_steps": 4}

#: What the v5 ids set: v4's, and the supply's pressure by Newton's method.
V5 = {**V4, "pressure_solve": "newton"}

#: What the R520S's reduced-pile v6 ids set: v5's, and a 4 ms physics step with
#: free-air steps of 2 (8 ms, as v5's 4 x 2 ms).
V6 = {**V5, "physics_step_s": 0.004, "free_air_steps": 2}

for _machine, _name in (("st14", "ST14"), ("r520s", "R520S")):
    for _task, _tname in (("dig", "Dig"), ("full", "Full")):
        for _pile, _pname in (("reduced", ""), ("rocks", "Rocks-")):
            # The rock-pile ids: rigid fragments in rapier3d, about 3x real time per env.
            kwargs = {"machine": _machine, "task": _task, **({"pile_model": "rocks"} if _pile == "rocks" else {})}
            _versions = [(1, {"observation_scaling": "raw"}), (2, V2), (3, V3), (4, V4), (5, V5)]
            if _machine == "r520s" and _pile == "reduced":
                _versions.append((6, V6))
            for _version, _learnable in _versions:
                register(
                    id=f"LoaderGym/{_name}-{_pname}{_tname}-v{_version}",
                    entry_point="loader_gym.env:LoaderGymEnv",
                    vector_entry_point="loader_gym.vector:LoaderGymVectorEnv",
                    kwargs={**kwargs, **_learnable},
                )

__all__ = ["ComparisonError", "compare", "protocol", "Connection", "LoaderGymEnv", "LoaderGymVectorEnv", "SB3VecEnv", "LoaderGymError", "ProtocolMismatch", "ServerNotFound", "ServerUnavailable", "V2", "V3", "V4", "V5", "V6", "VERSION", "evaluate", "score"]
