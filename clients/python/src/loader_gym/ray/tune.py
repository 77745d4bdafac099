"""Ray Tune over Evaluate: a trainable that digs a trial's parameters on its node's
server and reports the dig-efficiency metrics and the evaluation protocol's score
(v2: productivity over the machine's cycle, t/h).

The trial's config holds the policy's parameter overrides (target, kp, ki,
integral_max, brake, throttle, entry_force, breakout_extension_m); the machine,
pile, policy, seeds and number of digs are the trainable's own arguments, so every
trial digs the same seeds (common random numbers) and trials differ only by their
parameters. Works with any Tune search algorithm and scheduler (one report per
trial). A server that dies mid-trial fails the trial; with Tune's `FailureConfig`
the trial is retried, and its retry connects to the node's replacement server."""

from __future__ import annotations

import math

import numpy as np
import ray
from ray import tune

from ..tune import arrays, digs, score
from .servers import connection

#: The metrics each trial reports.
METRICS = ("score", "td", "Wd", "Md", "success", "digs")


def summary(result: dict) -> dict:
    """An `evaluate` result as Tune metrics: `score` (the protocol's, v2:
    productivity over the machine's cycle, failures charged their time) [t/h]; td, Wd, Md
    as means over the successful digs (NaN if none) [s, the work unit, kg]; success
    as a fraction; the number of digs."""
    ok = result["success"]

    def mean(a):
        return float(np.mean(a[ok])) if ok.any() else math.nan

    return {
        "score": score(result),
        "td": mean(result["dig_time_s"]),
        "Wd": mean(result["dig_work"]),
        "Md": mean(result["payload_weighed_kg"]),
        "success": float(np.mean(ok)) if ok.size else math.nan,
        "digs": int(ok.size),
    }


def trainable(*, machine: str = "st14", pile: str = "drift165_granite", policy: str = "case3", episodes: int = 10, seed: int = 1, report_every: int | None = None):
    """A Tune function trainable: evaluates the trial's config (parameter overrides
    of `policy`) on `episodes` digs from `seed` on its node's server and reports
    `summary()`'s metrics of the digs so far, with the node's id and the server's
    address (`node_id`, `server`): once at the end, or every `report_every` digs as
    they stream in (each report a training iteration, so a scheduler such as ASHA
    can stop a poor trial after its first digs). Bad parameters raise the server's
    error naming the field and its allowed range (the trial errors; the search goes
    on)."""
    if not isinstance(episodes, int) or isinstance(episodes, bool) or episodes < 1:
        raise ValueError(f"episodes = {episodes!r}: allowed a whole number from 1")
    every = episodes if report_every is None else report_every
    if not isinstance(every, int) or isinstance(every, bool) or not 1 <= every <= episodes:
        raise ValueError(f"report_every = {report_every!r}: allowed a whole number from 1 to episodes ({episodes}), or None for once at the end")

    def evaluate_trial(config: dict):
        with connection() as conn:
            where = {"node_id": ray.get_runtime_context().get_node_id(), "server": conn.address}
            rows = []
            for row in digs(dict(config), connection=conn, machine=machine, pile=pile, policy=policy, seed=seed, episodes=episodes):
                rows.append(row)
                if len(rows) % every == 0 or len(rows) == episodes:
                    tune.report({**summary(arrays(rows, machine)), **where})

    evaluate_trial.__name__ = f"loader_gym_{machine}_{policy}"
    return evaluate_trial
