"""Tuning helpers over the Evaluate RPC: many seeded digs server-side, one call."""

from __future__ import annotations

import grpc
import numpy as np

from loadergym.v3 import loadergym_pb2 as pb

from .connection import Connection, LoaderGymError, require_revision


def score(result: dict) -> float:
    """The evaluation protocol's score of an `evaluate` result: the weighed payload of
    the successful digs per second in the dig, failures counted (their time, no
    payload) [t/s]; NaN if no dig entered the pile."""
    pay = np.where(result["success"], np.nan_to_num(result["payload_weighed_kg"]), 0.0).sum()
    time = float(np.sum(result["digging_s"]))
    return float(pay / 1000.0 / time) if time > 0.0 else float("nan")


PLANT_OVERRIDES = ("free_air_steps", "pressure_solve", "physics_step_s")


def check_overrides(owner: str, overrides: dict) -> None:
    """Raises TypeError naming the first keyword that is no plant override."""
    for k in overrides:
        if k not in PLANT_OVERRIDES:
            raise TypeError(f"{owner}() got an unexpected keyword argument {k!r}; the plant's overrides are {', '.join(PLANT_OVERRIDES)}")


def digs(params: dict | None = None, *, connection: Connection, machine: str = "st14", pile: str = "drift165_granite", policy: str = "case3", seed: int = 1, episodes: int = 20, revision: int = 0, **overrides):
    """Yields each dig's result (an `EvaluateEpisode`) as the server streams it, in
    seed order; `arrays(rows)` turns those so far into `evaluate`'s arrays."""
    check_overrides("digs", overrides)
    if not isinstance(revision, int) or isinstance(revision, bool) or revision < 0:
        raise ValueError(f"revision = {revision!r}: allowed 0 (the latest) or a revision number")
    require_revision(connection, revision)
    req = pb.EvaluateRequest(machine=machine, pile=pile, policy=policy, params={k: float(v) for k, v in (params or {}).items()}, seed=seed, episodes=episodes, revision=revision)
    if overrides:
        req.overrides.CopyFrom(pb.RevisionOverrides(**overrides))
    try:
        yield from connection.stub.Evaluate(req)
    except grpc.RpcError as e:
        raise LoaderGymError(e.code(), e.details()) from None


def arrays(rows) -> dict:
    """Dig results as `evaluate` returns them (NaN where a dig did not get that far)."""
    opt = lambda m, f: getattr(m, f) if m.HasField(f) else np.nan  # noqa: E731
    return {
        "seed": np.array([r.seed for r in rows]),
        "success": np.array([r.success for r in rows], dtype=bool),
        "dig_time_s": np.array([opt(r, "dig_time_s") for r in rows], dtype=np.float64),
        "dig_work": np.array([opt(r, "dig_work") for r in rows], dtype=np.float64),
        "payload_weighed_kg": np.array([opt(r, "payload_weighed_kg") for r in rows], dtype=np.float64),
        "payload_true_kg": np.array([r.payload_true_kg for r in rows], dtype=np.float64),
        "saturation_fraction": np.array([r.saturation_fraction for r in rows], dtype=np.float64),
        "digging_s": np.array([r.digging_s for r in rows], dtype=np.float64),
    }


def evaluate(params: dict | None = None, *, machine: str = "st14", pile: str = "drift165_granite", policy: str = "case3", seed: int = 1, episodes: int = 20, revision: int = 0, connection: Connection | None = None, **overrides) -> dict:
    """Runs a built-in policy with parameter overrides (target, kp, ki, integral_max,
    brake, throttle, entry_force, breakout_extension_m) on `episodes` seeds and
    returns arrays: seed, success, dig_time_s, dig_work, payload_weighed_kg,
    payload_true_kg, saturation_fraction (NaN where a dig did not get that far), and
    digging_s (time in the dig: entry to breakout or to the failure, 0 if never
    entered). `score(r)` gives the evaluation protocol's score of such a result.
    The plant is the env revision `revision`'s (0, the default, for the latest);
    `free_air_steps=`, `pressure_solve=` and `physics_step_s=` set its plant knobs
    over it (RevisionOverrides)."""
    check_overrides("evaluate", overrides)
    own = connection is None
    conn = connection or Connection()
    try:
        return arrays(list(digs(params, connection=conn, machine=machine, pile=pile, policy=policy, seed=seed, episodes=episodes, revision=revision, **overrides)))
    finally:
        if own:
            conn.close()
