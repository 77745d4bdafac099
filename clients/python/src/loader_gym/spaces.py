"""Env configs, spaces from the server's spec, and infos as Python values."""

from __future__ import annotations

import itertools
import math

import numpy as np
from gymnasium import spaces

from loadergym.v3 import loadergym_pb2 as pb

PHASES = {pb.PHASE_UNSPECIFIED: "unspecified", pb.PHASE_ENTRY: "entry", pb.PHASE_DIG: "dig", pb.PHASE_BREAKOUT: "breakout", pb.PHASE_DONE: "done", pb.PHASE_FAILED: "failed"}

AUTORESET = {"next_step": pb.AUTORESET_MODE_NEXT_STEP, "same_step": pb.AUTORESET_MODE_SAME_STEP, "disabled": pb.AUTORESET_MODE_DISABLED}


VARIABILITY = ("entry", "floor", "face", "spillage", "heterogeneity", "sensor")


#: The knobs a revision fixes, each settable over it by keyword (RevisionOverrides).
OVERRIDE_KEYWORDS = tuple(pb.RevisionOverrides.DESCRIPTOR.fields_by_name)

# EnvConfig fields a caller sets by keyword (machine, task and the autoreset mode
# are arguments of their own), and the revision's knobs.
CONFIG_KEYWORDS = tuple(f for f in pb.EnvConfig.DESCRIPTOR.fields_by_name if f not in ("machine", "task", "autoreset_mode", "overrides")) + OVERRIDE_KEYWORDS


def check_keywords(owner: str, kwargs: dict):
    """Raises TypeError naming the first keyword that is no EnvConfig field."""
    for k in kwargs:
        if k not in CONFIG_KEYWORDS:
            raise TypeError(f"{owner}() got an unexpected keyword argument {k!r}; EnvConfig keywords are {', '.join(CONFIG_KEYWORDS)}")


def env_config(machine: str = "st14", task: str = "dig", autoreset: str = "disabled", **kwargs) -> pb.EnvConfig:
    """An EnvConfig; keyword arguments are EnvConfig fields (reward as a dict, each
    `*_variability` as a number or a (min, max) pair; `revision`, 0 or unset for the
    latest) and RevisionOverrides fields, set over the revision. Unknown keywords and values of
    the wrong type raise TypeError, before any server is involved."""
    check_keywords("env_config", kwargs)
    if autoreset not in AUTORESET:
        raise ValueError(f"autoreset = {autoreset!r}: allowed {', '.join(AUTORESET)}")
    reward = kwargs.pop("reward", None)
    ranges = {}
    for source in VARIABILITY:
        key = f"{source}_variability"
        if key in kwargs:
            v = kwargs.pop(key)
            lo, hi = (v, v) if isinstance(v, (int, float)) else v
            ranges[key] = pb.Range(min=float(lo), max=float(hi))
    overrides = {k: kwargs.pop(k) for k in OVERRIDE_KEYWORDS if k in kwargs}
    cfg = pb.EnvConfig(machine=machine, task=task, autoreset_mode=AUTORESET[autoreset], **kwargs)
    if overrides:
        cfg.overrides.CopyFrom(pb.RevisionOverrides(**overrides))
    if reward is not None:
        cfg.reward.CopyFrom(pb.RewardWeights(**reward))
    for key, r in ranges.items():
        getattr(cfg, key).CopyFrom(r)
    return cfg


def box(components) -> spaces.Box:
    low = np.array([c.low for c in components], dtype=np.float32)
    high = np.array([c.high for c in components], dtype=np.float32)
    return spaces.Box(low=low, high=high, shape=low.shape, dtype=np.float32)


def _opt(x: float):
    return None if math.isnan(x) else x


#: The info's float64 columns, in BatchInfo's (and `PackedArrays.info_f64`'s) order.
F64_COLUMNS = ("dig_time_s", "dig_work", "payload_weighed_kg", "payload_true_kg", "reward_time", "reward_work", "reward_payload", "reward_failure", "time_s", "dig_work_true_j", "wheel_slip_fraction")
#: Those unset (NaN, None in the info) until an episode ends having got that far.
_OPTIONAL = ("dig_time_s", "dig_work", "payload_weighed_kg", "dig_work_true_j", "wheel_slip_fraction")


def f64_columns(info: pb.BatchInfo, n: int, packed: bytes = b"") -> dict:
    """The info's float64 columns as arrays: from `packed` (PackedArrays.info_f64,
    one memcpy) when given, else from the repeated fields."""
    if packed:
        block = np.frombuffer(packed, dtype="<f8").reshape(len(F64_COLUMNS), n).copy()
        return dict(zip(F64_COLUMNS, block))
    return {k: np.array(getattr(info, k), dtype=np.float64) for k in F64_COLUMNS}


def info_dict(info: pb.BatchInfo, i: int, action_len: int, columns: dict | None = None) -> dict:
    """Env i's info (no timestamps: identical for identical seeds and actions);
    `columns` are the float64 columns when they came packed."""
    value = (lambda k: float(columns[k][i])) if columns is not None else (lambda k: getattr(info, k)[i])
    out = {"phase": PHASES.get(info.phase[i], "unknown"), "failure": info.failure[i]}
    for k in F64_COLUMNS:
        out[k] = _opt(value(k)) if k in _OPTIONAL else value(k)
        if k == "payload_true_kg":
            out["baseline_action"] = np.array(info.baseline_action[i * action_len : (i + 1) * action_len], dtype=np.float32)
    # Not "episode": that key belongs to Monitor / RecordEpisodeStatistics.
    out["episode_index"] = info.episode[i]
    return out


def info_dicts(info: pb.BatchInfo, n: int, action_len: int, columns: dict | None = None, envs=None) -> list:
    """`info_dict` of each env in `envs` (all n when None), built column by column:
    each column is taken once as a Python list, not an element at a time per env,
    and each dict is one literal (256 envs' dicts in a sixth of the time). Keys,
    order and values are `info_dict`'s; each baseline action is a row of one array
    made for the call."""
    envs = np.arange(n) if envs is None else np.asarray(envs, dtype=np.intp)
    cols = columns if columns is not None else f64_columns(info, n)
    v = {k: cols[k][envs].tolist() for k in F64_COLUMNS if k not in _OPTIONAL}
    for k in _OPTIONAL:
        x = cols[k][envs]
        o = x.astype(object)  # Python floats
        o[np.isnan(x)] = None
        v[k] = o.tolist()
    # No rows where the response carries no baseline actions (info_dict's empty slice).
    a = np.array(info.baseline_action, dtype=np.float32)
    actions = list(a.reshape(n, -1)[envs] if len(a) == n * action_len else np.zeros((len(envs), 0), dtype=np.float32))
    phases = _phase_names(info)[envs].tolist()
    failures = np.array(info.failure, dtype=object)[envs].tolist()
    episodes = np.array(info.episode, dtype=np.int64)[envs].tolist()
    rows = zip(phases, failures, *(v[k] for k in F64_COLUMNS), actions, episodes)
    return [
        {
            "phase": ph,
            "failure": fa,
            "dig_time_s": td,
            "dig_work": wd,
            "payload_weighed_kg": mw,
            "payload_true_kg": mt,
            "baseline_action": ba,
            "reward_time": rt,
            "reward_work": rw,
            "reward_payload": rp,
            "reward_failure": rf,
            "time_s": ts,
            "dig_work_true_j": wt,
            "wheel_slip_fraction": ws,
            "episode_index": ep,
        }
        for ph, fa, td, wd, mw, mt, rt, rw, rp, rf, ts, wt, ws, ba, ep in rows
    ]


def _phase_names(info: pb.BatchInfo) -> np.ndarray:
    """The phases as names (an object array), "unknown" for values outside the enum;
    `dict.get` mapped in C, not a Python loop (256 envs in half the time, and no
    numpy set-up that would slow a small batch)."""
    return np.array(list(map(PHASES.get, info.phase, itertools.repeat("unknown"))), dtype=object)


def info_columns(r, n: int):
    """The float64 columns of a step or reset response's info and final info (None
    without one), packed or plain."""
    packed = r.packed if r.HasField("packed") else None
    info = f64_columns(r.info, n, packed.info_f64 if packed else b"")
    has_final = hasattr(r, "final_info") and r.HasField("final_info")
    final = f64_columns(r.final_info, n, packed.final_info_f64 if packed else b"") if has_final else None
    return info, final


def info_arrays(info: pb.BatchInfo, n: int, action_len: int, columns: dict | None = None) -> dict:
    """The infos of n envs as a dict of arrays (Gymnasium vector-env layout);
    `columns`: the float64 columns (`info_columns`), else read from `info`."""
    out = {
        "phase": _phase_names(info),
        "failure": np.array(list(info.failure), dtype=object),
        **(columns if columns is not None else f64_columns(info, n)),
        "episode_index": np.array(info.episode, dtype=np.int64),
    }
    if len(info.baseline_action) == n * action_len:
        out["baseline_action"] = np.array(info.baseline_action, dtype=np.float32).reshape(n, action_len)
    return out
