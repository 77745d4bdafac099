"""Comparing an agent with the ALC under the evaluation protocol: the agent and the
ALC (the env's `info["baseline_action"]`, the ALC's command in the same state) dig
the same seeds of the same env id (common random numbers: the same pile, floor,
start and sensor noise for both); each finished seed's two digs are appended to
`digs.csv` at once, so an interrupted comparison keeps them; then `loader-gym
compare-report` (the binary this package carries) computes the paired statistics
and writes the report folder, the same report `loader-gym compare` writes for
built-in policies."""

from __future__ import annotations

import inspect
import json
import math
import os
import pathlib
import subprocess
import sys

import gymnasium as gym
import numpy as np

from .connection import REVISION, LoaderGymError, find_binary

DIGS_HEADER = "side,label,seed,success,outcome,dig_time_s,digging_s,dig_work,payload_weighed_kg,payload_true_kg,saturation_fraction,dig_work_true_j,wheel_slip_fraction"
TRACES_HEADER = "side,seed,time_s,bucket_command,payload_true_kg"


class ComparisonError(RuntimeError):
    """The agent failed a dig: it raised, or returned an action that is no action."""


def protocol(version: int = 2) -> dict:
    """The evaluation protocol `version` (2, the default: productivity over each
    machine's cycle, under "cycles"; 1: payload per second of dig) as the server's
    binary defines it: evaluation seeds, digs, statistics."""
    if version not in (1, 2):
        raise ValueError(f"version = {version!r}: allowed 1, 2")
    out = subprocess.run([find_binary(), "protocol", "--protocol", str(version)], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def _policy(agent):
    """A function of (observation, info) to action: `agent`'s SB3-style `predict`, or
    `agent` itself, called with the info too when it takes two arguments."""
    if hasattr(agent, "predict"):
        return lambda obs, info: agent.predict(obs, deterministic=True)[0]
    if callable(agent):
        try:
            takes_info = len(inspect.signature(agent).parameters) >= 2
        except (TypeError, ValueError):
            takes_info = False
        return agent if takes_info else (lambda obs, info: agent(obs))
    raise TypeError(f"agent = {agent!r}: allowed a callable from observation to action, or an object with predict(obs, deterministic=True)")


def _clean(s) -> str:
    return str(s).replace(",", ";").replace("\n", ";")


def _num(v) -> str:
    return "" if v is None or (isinstance(v, float) and math.isnan(v)) else repr(float(v))


class _Dig:
    """One dig by one side: its row and trace."""

    def __init__(self, env, seed: int, act, who: str, where: str, bucket: int):
        obs, info = env.reset(seed=seed)
        space = env.action_space
        self.trace = []
        entry = info["time_s"] if info["phase"] == "dig" else None
        dig_steps = saturated = 0
        t = 0
        while True:
            t += 1
            try:
                action = act(obs, info)
            except Exception as e:  # noqa: BLE001 - any failure of the agent is named
                raise ComparisonError(f"{where}, step {t}: {who} raised {type(e).__name__}: {e}") from e
            try:
                a = np.asarray(action, dtype=np.float32).reshape(space.shape)
            except (TypeError, ValueError):
                raise ComparisonError(f"{where}, step {t}: {who} returned {action!r}: allowed {space.shape[0]} floats in [{space.low.tolist()}, {space.high.tolist()}]") from None
            if not (np.all(np.isfinite(a)) and space.contains(a)):
                raise ComparisonError(f"{where}, step {t}: {who} returned {a.tolist()}: allowed {space.shape[0]} finite floats in [{space.low.tolist()}, {space.high.tolist()}]")
            try:
                obs, _, term, trunc, info = env.step(a)
            except LoaderGymError as e:
                raise ComparisonError(f"{where}, step {t}: the server refused {who}'s action {a.tolist()}: {e.message}") from e
            if entry is None and info["phase"] == "dig":
                entry = info["time_s"]
            if info["phase"] == "dig":
                dig_steps += 1
                saturated += abs(float(a[bucket])) >= 0.999
            self.trace.append((info["time_s"], float(a[bucket]), info["payload_true_kg"]))
            if term or trunc:
                break
        success = info["phase"] == "done"
        dig_time = info["dig_time_s"]
        if success and dig_time is not None:
            digging = dig_time
        else:
            digging = 0.0 if entry is None else info["time_s"] - entry
        self.row = {
            "seed": seed,
            "success": success,
            "outcome": "success" if success else (info["failure"] or "time limit"),
            "dig_time_s": dig_time,
            "digging_s": digging,
            "dig_work": info["dig_work"],
            "payload_weighed_kg": info["payload_weighed_kg"] if success else None,
            "payload_true_kg": info["payload_true_kg"],
            "saturation_fraction": saturated / dig_steps if dig_steps else 0.0,
            "dig_work_true_j": info.get("dig_work_true_j"),
            "wheel_slip_fraction": info.get("wheel_slip_fraction"),
        }

    def line(self, side: str, label: str) -> str:
        r = self.row
        return ",".join(
            [side, _clean(label), str(r["seed"]), "true" if r["success"] else "false", _clean(r["outcome"]), _num(r["dig_time_s"]), _num(r["digging_s"]),
             _num(r["dig_work"]), _num(r["payload_weighed_kg"]), _num(r["payload_true_kg"]), _num(r["saturation_fraction"]),
             _num(r["dig_work_true_j"]), _num(r["wheel_slip_fraction"])]
        )


def compare(agent, env_id: str = f"LoaderGym/ST14-Dig-v{REVISION}", *, digs: int | None = None, seeds=None, out="reports/compare", label: str = "agent",
            address: str | None = None, progress: bool = True, protocol_version: int = 2, cycle_s: float | None = None, **env_kwargs) -> dict:
    """Runs `agent` and the ALC on the same seeds of `env_id` and writes the report
    folder `out` (report.md, digs.csv, traces.csv, summary.json, figures).

    `agent`: a callable from observation to action (or from observation and info,
    when it takes two arguments: `info["baseline_action"]` is the ALC's command), or
    anything with a stable-baselines3-style `predict(obs, deterministic=True)`. Seeds: the
    protocol's evaluation seeds (the first `digs` of them), or `seeds`. Returns the
    summary (the metrics with each side's estimate, the paired difference and their
    95 % intervals, and the verdicts) with the per-dig rows under "digs" and the
    report's path under "report". Raises ComparisonError naming the dig and the step
    when the agent raises or returns an action that is no action.

    `protocol_version`: 2 (the default) scores productivity over the machine's cycle
    (`cycle_s` for a site's own overhead per attempt), 1 payload per second of dig."""
    act_agent = _policy(agent)
    spec = gym.spec(env_id)
    machine = spec.kwargs.get("machine", "st14")
    if protocol_version == 1 and cycle_s is not None:
        raise ValueError("cycle_s: protocol 1 charges no cycle; allowed with protocol_version=2")
    p = protocol(protocol_version)
    if seeds is None:
        n = p["evaluation_digs"] if digs is None else int(digs)
        if n < 1:
            raise ValueError(f"digs = {digs}: allowed at least 1")
        seeds = [p["first_evaluation_seed"] + i for i in range(n)]
    seeds = [int(s) for s in seeds]
    if label == "ALC":
        raise ValueError("label = 'ALC': that is the other side's name")
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    env = gym.make(env_id, address=address, **env_kwargs)
    try:
        names = [c.name for c in env.unwrapped.spec_pb.actions]
        bucket = names.index("bucket_valve")
        rows = []
        traces = {"a": [], "b": []}
        with open(out / "digs.csv", "w") as f:
            f.write(DIGS_HEADER + "\n")
            for k, seed in enumerate(seeds):
                where = f"dig {k + 1} of {len(seeds)} (seed {seed})"
                a = _Dig(env, seed, act_agent, label, where, bucket)
                b = _Dig(env, seed, lambda obs, info: info["baseline_action"], "the ALC", where, bucket)
                f.write(a.line("a", label) + "\n" + b.line("b", "ALC") + "\n")
                f.flush()
                rows += [{"side": label, **a.row}, {"side": "ALC", **b.row}]
                traces["a"].append((seed, a.trace))
                traces["b"].append((seed, b.trace))
                if progress and ((k + 1) % 10 == 0 or k + 1 == len(seeds)):
                    print(f"compare: {k + 1}/{len(seeds)} seeds", file=sys.stderr, flush=True)
    finally:
        env.close()
    with open(out / "traces.csv", "w") as f:
        f.write(TRACES_HEADER + "\n")
        for side in ("a", "b"):
            for seed, trace in traces[side]:
                f.writelines(f"{side},{seed},{t!r},{c!r},{m!r}\n" for t, c, m in trace)
    cmd = [find_binary(), "compare-report", "--digs", str(out / "digs.csv"), "--traces", str(out / "traces.csv"), "--subject", env_id, "--machine", machine, "--out", str(out),
           "--protocol", str(protocol_version)]
    if cycle_s is not None:
        cmd.append(f"--cycle-s={float(cycle_s)!r}")
    run = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "RUST_BACKTRACE": "0"})
    if run.returncode != 0:
        raise RuntimeError(f"loader-gym compare-report failed: {run.stderr.strip()}")
    summary = json.loads((out / "summary.json").read_text())
    summary["digs"] = rows
    summary["report"] = str(out / "report.md")
    return summary
