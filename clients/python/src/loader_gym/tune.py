"""Tuning helpers over the Evaluate RPC: many seeded digs server-side, one call."""

from __future__ import annotations

import grpc
import numpy as np

from loadergym.v2 import loadergym_pb2 as pb

from .connection import Connection, LoaderGymError, require_features


def score(result: dict) -> float:
    """The evaluation protocol's score of an `evaluate` result: the weighed payload of
    the successful digs per second in the dig, failures counted (their time, no
    payload) [t/s]; NaN if no dig entered the pile."""
    pay = np.where(result["success"], np.nan_to_num(result["payload_weighed_kg"]), 0.0).sum()
    time = float(np.sum(result["digging_s"]))
    return float(pay / 1000.0 / time) if time > 0.0 else float("nan")


def digs(params: dict | None = None, *, connection: Connection, machine: str = "st14", pile: str = "drift165_granite", policy: str = "case3", seed: int = 1, episodes: int = 20, free_air_steps: int = 0, pressure_solve: str = "", physics_step_s: float = 0.0):
    """Yields each dig's result (an `EvaluateEpisode`) as the server streams it, in
    seed order; `arrays(rows)` turns those so far into `evaluate`'s arrays."""
    if not isinstance(free_air_steps, int) or isinstance(free_air_steps, bool) or free_air_steps < 0:
        raise ValueError(f"free_air_steps = {free_air_steps!r}: allowed a whole number from 0 (the server checks the upper bound)")
    if not isinstance(pressure_solve, str):
        raise ValueError(f"pressure_solve = {pressure_solve!r}: allowed a name (the server checks it: bracketed, newton)")
    if not isinstance(physics_step_s, (int, float)) or isinstance(physics_step_s, bool):
        raise ValueError(f"physics_step_s = {physics_step_s!r}: allowed a number of seconds (the server checks it: 0 or [0.0005, 0.005])")
    require_features(connection, pressure_solve, physics_step_s)
    req = pb.EvaluateRequest(machine=machine, pile=pile, policy=policy, params={k: float(v) for k, v in (params or {}).items()}, seed=seed, episodes=episodes, free_air_steps=free_air_steps, pressure_solve=pressure_solve, physics_step_s=physics_step_s)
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


def evaluate(params: dict | None = None, *, machine: str = "st14", pile: str = "drift165_granite", policy: str = "case3", seed: int = 1, episodes: int = 20, free_air_steps: int = 0, pressure_solve: str = "", physics_step_s: float = 0.0, connection: Connection | None = None) -> dict:
    """Runs a built-in policy with parameter overrides (target, kp, ki, integral_max,
    brake, throttle, entry_force, breakout_extension_m) on `episodes` seeds and
    returns arrays: seed, success, dig_time_s, dig_work, payload_weighed_kg,
    payload_true_kg, saturation_fraction (NaN where a dig did not get that far), and
    digging_s (time in the dig: entry to breakout or to the failure, 0 if never
    entered). `score(r)` gives the evaluation protocol's score of such a result.
    `free_air_steps=4` integrates four physics steps as one while nothing touches the
    bucket (as the v4 env ids do): 1.0-1.9x faster by policy, the mean metrics within 1.2 %; 0
    (default) steps every physics step. `pressure_solve="newton"` finds the supply's
    pressure by Newton's method (as the v5 env ids do): the same digs to the solver's
    1 Pa, R520S digs about 1.3x faster; "" (default) is the bracketed search.
    `physics_step_s=0.004` steps the plant at 4 ms (as the R520S's v6 env ids do,
    with `free_air_steps=2`); 0 (default) at the machine's own step."""
    own = connection is None
    conn = connection or Connection()
    try:
        return arrays(list(digs(params, connection=conn, machine=machine, pile=pile, policy=policy, seed=seed, episodes=episodes, free_air_steps=free_air_steps, pressure_solve=pressure_solve, physics_step_s=physics_step_s)))
    finally:
        if own:
            conn.close()
