"""Tuning helpers over the Evaluate RPC: many seeded digs server-side, one call."""

from __future__ import annotations

import functools
import math

import grpc
import numpy as np

from loadergym.v3 import loadergym_pb2 as pb

from .connection import Connection, LoaderGymError, require_revision


@functools.lru_cache(maxsize=None)
def _cycles() -> dict:
    """Each built-in machine's protocol v2 cycle, as the binary defines it."""
    from .compare import protocol

    return protocol(2)["cycles"]


def score(result: dict, machine: str | None = None, *, protocol: int = 2, cycle_s: float | None = None) -> float:
    """The evaluation protocol's score of an `evaluate` result. Protocol 2 (the
    default): productivity [t/h], the weighed payload of the successful digs over the
    time of all attempts, each charged its time in the dig and the machine's cycle
    overhead (`cycle_s` for a site's own), a failed one its re-approach besides
    (`loader_gym.protocol()["cycles"]`). Protocol 1: weighed payload per second in
    the dig [t/s]. The machine is `result["machine"]` (set by `evaluate`) unless
    given. NaN if no time was spent."""
    pay = np.where(result["success"], np.nan_to_num(result["payload_weighed_kg"]), 0.0).sum()
    if protocol == 1:
        if cycle_s is not None:
            raise ValueError("cycle_s: protocol 1 charges no cycle; allowed with protocol=2")
        time = float(np.sum(result["digging_s"]))
        return float(pay / 1000.0 / time) if time > 0.0 else float("nan")
    if protocol != 2:
        raise ValueError(f"protocol = {protocol!r}: allowed 1, 2")
    name = machine or result.get("machine") or "st14"
    cycles = _cycles()
    if name not in cycles and cycle_s is None:
        raise ValueError(f"machine = {name!r}: allowed {', '.join(sorted(cycles))}, or give cycle_s")
    c = cycles.get(name, {"overhead_s": 0.0, "reapproach_s": 0.0})
    overhead = c["overhead_s"] if cycle_s is None else float(cycle_s)
    if not (math.isfinite(overhead) and 0.0 <= overhead <= 3600.0):
        raise ValueError(f"cycle_s = {cycle_s!r}: allowed 0 to 3600 s")
    failures = float(np.sum(~np.asarray(result["success"], dtype=bool)))
    time = float(np.sum(result["digging_s"])) + overhead * len(result["success"]) + c["reapproach_s"] * failures
    return float(pay / 1000.0 / time * 3600.0) if time > 0.0 else float("nan")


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


def arrays(rows, machine: str | None = None) -> dict:
    """Dig results as `evaluate` returns them (NaN where a dig did not get that far),
    with the machine they were dug on (for `score`'s cycle)."""
    opt = lambda m, f: getattr(m, f) if m.HasField(f) else np.nan  # noqa: E731
    return {
        "machine": machine,
        "seed": np.array([r.seed for r in rows]),
        "success": np.array([r.success for r in rows], dtype=bool),
        "dig_time_s": np.array([opt(r, "dig_time_s") for r in rows], dtype=np.float64),
        "dig_work": np.array([opt(r, "dig_work") for r in rows], dtype=np.float64),
        "payload_weighed_kg": np.array([opt(r, "payload_weighed_kg") for r in rows], dtype=np.float64),
        "payload_true_kg": np.array([r.payload_true_kg for r in rows], dtype=np.float64),
        "saturation_fraction": np.array([r.saturation_fraction for r in rows], dtype=np.float64),
        "digging_s": np.array([r.digging_s for r in rows], dtype=np.float64),
        "dig_work_true_j": np.array([opt(r, "dig_work_true_j") for r in rows], dtype=np.float64),
        "wheel_slip_fraction": np.array([opt(r, "wheel_slip_fraction") for r in rows], dtype=np.float64),
    }


def evaluate(params: dict | None = None, *, machine: str = "st14", pile: str = "drift165_granite", policy: str = "case3", seed: int = 1, episodes: int = 20, revision: int = 0, connection: Connection | None = None, **overrides) -> dict:
    """Runs a built-in policy with parameter overrides (target, kp, ki, integral_max,
    brake, throttle, entry_force, breakout_extension_m) on `episodes` seeds and
    returns arrays: seed, success, dig_time_s, dig_work, payload_weighed_kg,
    payload_true_kg, saturation_fraction (NaN where a dig did not get that far), and
    digging_s (time in the dig: entry to breakout or to the failure, 0 if never
    entered), and "machine". `score(r)` gives the evaluation protocol's score of such a
    result (v2: productivity over the machine's cycle, t/h).
    The plant is the env revision `revision`'s (0, the default, for the latest);
    `free_air_steps=`, `pressure_solve=` and `physics_step_s=` set its plant knobs
    over it (RevisionOverrides)."""
    check_overrides("evaluate", overrides)
    own = connection is None
    conn = connection or Connection()
    try:
        return arrays(list(digs(params, connection=conn, machine=machine, pile=pile, policy=policy, seed=seed, episodes=episodes, revision=revision, **overrides)), machine)
    finally:
        if own:
            conn.close()
