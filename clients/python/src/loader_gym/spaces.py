"""Env configs, spaces from the server's spec, and infos as Python values."""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

from loadergym.v2 import loadergym_pb2 as pb

PHASES = {pb.PHASE_UNSPECIFIED: "unspecified", pb.PHASE_ENTRY: "entry", pb.PHASE_DIG: "dig", pb.PHASE_BREAKOUT: "breakout", pb.PHASE_DONE: "done", pb.PHASE_FAILED: "failed"}

AUTORESET = {"next_step": pb.AUTORESET_MODE_NEXT_STEP, "same_step": pb.AUTORESET_MODE_SAME_STEP, "disabled": pb.AUTORESET_MODE_DISABLED}


VARIABILITY = ("entry", "floor", "face", "spillage", "heterogeneity", "sensor")


# EnvConfig fields a caller sets by keyword (machine, task and the autoreset mode
# are arguments of their own).
CONFIG_KEYWORDS = tuple(f for f in pb.EnvConfig.DESCRIPTOR.fields_by_name if f not in ("machine", "task", "autoreset_mode"))


def check_keywords(owner: str, kwargs: dict):
    """Raises TypeError naming the first keyword that is no EnvConfig field."""
    for k in kwargs:
        if k not in CONFIG_KEYWORDS:
            raise TypeError(f"{owner}() got an unexpected keyword argument {k!r}; EnvConfig keywords are {', '.join(CONFIG_KEYWORDS)}")


def env_config(machine: str = "st14", task: str = "dig", autoreset: str = "disabled", **kwargs) -> pb.EnvConfig:
    """An EnvConfig; keyword arguments are EnvConfig fields (reward as a dict, each
    `*_variability` as a number or a (min, max) pair). Unknown keywords and values of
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
    cfg = pb.EnvConfig(machine=machine, task=task, autoreset_mode=AUTORESET[autoreset], **kwargs)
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


def info_dict(info: pb.BatchInfo, i: int, action_len: int) -> dict:
    """Env i's info (no timestamps: identical for identical seeds and actions)."""
    return {
        "phase": PHASES.get(info.phase[i], "unknown"),
        "failure": info.failure[i],
        "dig_time_s": _opt(info.dig_time_s[i]),
        "dig_work": _opt(info.dig_work[i]),
        "payload_weighed_kg": _opt(info.payload_weighed_kg[i]),
        "payload_true_kg": info.payload_true_kg[i],
        "baseline_action": np.array(info.baseline_action[i * action_len : (i + 1) * action_len], dtype=np.float32),
        "reward_time": info.reward_time[i],
        "reward_work": info.reward_work[i],
        "reward_payload": info.reward_payload[i],
        "reward_failure": info.reward_failure[i],
        "time_s": info.time_s[i],
        # Not "episode": that key belongs to Monitor / RecordEpisodeStatistics.
        "episode_index": info.episode[i],
    }


def info_arrays(info: pb.BatchInfo, n: int, action_len: int) -> dict:
    """The infos of n envs as a dict of arrays (Gymnasium vector-env layout)."""
    out = {
        "phase": np.array([PHASES.get(p, "unknown") for p in info.phase], dtype=object),
        "failure": np.array(list(info.failure), dtype=object),
        "dig_time_s": np.array(info.dig_time_s, dtype=np.float64),
        "dig_work": np.array(info.dig_work, dtype=np.float64),
        "payload_weighed_kg": np.array(info.payload_weighed_kg, dtype=np.float64),
        "payload_true_kg": np.array(info.payload_true_kg, dtype=np.float64),
        "reward_time": np.array(info.reward_time),
        "reward_work": np.array(info.reward_work),
        "reward_payload": np.array(info.reward_payload),
        "reward_failure": np.array(info.reward_failure),
        "time_s": np.array(info.time_s),
        "episode_index": np.array(info.episode, dtype=np.int64),
    }
    if len(info.baseline_action) == n * action_len:
        out["baseline_action"] = np.array(info.baseline_action, dtype=np.float32).reshape(n, action_len)
    return out
