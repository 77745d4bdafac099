"""Every reduced-pile id keeps its trajectory: two seeded episodes' observations,
rewards, the ALC's commands and end flags under a fixed sequence of actions, hashed, against the hash pinned when the
id was published (`pinned_trajectories.json`). A change of what an id does needs a new
revision in the server's revision table (docs/revisions.md), and the old id keeps its
bits, so that published results stay comparable. `tests/revisions.rs` pins the same
revisions in `cargo test`.

The pins hold on the platform they were recorded on: the plant calls the C library's
`acos`, `exp`, `sin`, `cos` and `log`, and glibc picks their code by CPU (FMA, AVX2),
so another libc or CPU may give other last bits and then other digs. There the test
skips and says why. The rock-pile ids are not pinned (each pours its piles for seconds).

A new id gets its pin with `LOADER_GYM_RECORD_PINS=1` (it adds the ids the file lacks
and never rewrites a pin that is there)."""

from __future__ import annotations

import hashlib
import json
import os
import pathlib
import platform
import warnings

import gymnasium as gym
import numpy as np
import pytest

import loader_gym  # noqa: F401  (registers the ids)

PINS = pathlib.Path(__file__).with_name("pinned_trajectories.json")
SEEDS = (11, 12)
STEPS = 400


def platform_key() -> str:
    """What the plant's floating-point results depend on beyond its own code."""
    flags = set()
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("flags"):
                flags = set(line.split(":", 1)[1].split())
                break
    except OSError:
        pass
    libc, version = platform.libc_ver()
    cpu = " ".join(f for f in ("fma", "avx2", "avx512f") if f in flags)
    return f"{platform.system()} {platform.machine()} {libc}-{version} {cpu}".strip()


def pinned_ids() -> list[str]:
    return sorted(i for i in gym.registry if i.startswith("LoaderGym/") and "-Rocks-" not in i)


def action(space: gym.spaces.Box, baseline: np.ndarray, k: int) -> np.ndarray:
    """The k-th action: the ALC's command (`info["baseline_action"]`, so that the
    machine drives in, digs and breaks out in either task) moved by a fixed pattern of
    up to 0.2 either way; exact in any numpy (no random stream, no transcendental
    function)."""
    n = space.shape[0]
    nudge = np.array([0.4 * (((7 * k + 3 * i) % 11) / 10.0 - 0.5) for i in range(n)], dtype=np.float64)
    return np.clip(np.asarray(baseline, dtype=np.float64) + nudge, space.low, space.high).astype(space.dtype)


def trajectory_hash(env_id: str, address: str) -> str:
    h = hashlib.sha256()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # the older versions' notice
        env = gym.make(env_id, address=address)
    try:
        for seed in SEEDS:
            obs, info = env.reset(seed=seed)
            h.update(np.asarray(obs).tobytes())
            for k in range(STEPS):
                obs, reward, terminated, truncated, info = env.step(action(env.action_space, info["baseline_action"], k))
                h.update(np.asarray(obs).tobytes())
                h.update(np.float64(reward).tobytes())
                h.update(np.asarray(info["baseline_action"]).tobytes())
                h.update(bytes([terminated, truncated]))
                if terminated or truncated:
                    break
    finally:
        env.close()
    return h.hexdigest()


def test_every_reduced_pile_id_keeps_its_pinned_trajectory(address):
    pins = json.loads(PINS.read_text())
    here = platform_key()
    if pins["platform"] != here:
        pytest.skip(f"pins recorded on '{pins['platform']}', this is '{here}': its libm may round the last bits otherwise")
    assert pins["seeds"] == list(SEEDS) and pins["steps"] == STEPS, "the pins were recorded with other seeds or steps"
    ids = pinned_ids()
    assert len(ids) >= 24, ids
    got = {i: trajectory_hash(i, address) for i in ids}
    if os.environ.get("LOADER_GYM_RECORD_PINS") == "1":
        new = {i: h for i, h in got.items() if i not in pins["ids"]}
        pins["ids"] = dict(sorted({**pins["ids"], **new}.items()))
        PINS.write_text(json.dumps(pins, indent=1) + "\n")
    missing = [i for i in ids if i not in pins["ids"]]
    assert not missing, f"ids without a pin: {missing}; record them with LOADER_GYM_RECORD_PINS=1"
    changed = [i for i in ids if got[i] != pins["ids"][i]]
    assert not changed, (
        f"these ids no longer give their published trajectories: {changed}. A change of what an id "
        "does needs a new revision (server/src/gym/revision.rs); the old one keeps its bits"
    )


def test_the_hash_tells_ids_apart_and_repeats(address):
    # Guards the guard: different versions' dynamics or observations give different
    # hashes, and the same id hashes the same twice (the episode is deterministic).
    a = trajectory_hash("LoaderGym/R520S-Dig-v5", address)
    assert a == trajectory_hash("LoaderGym/R520S-Dig-v5", address)
    assert a != trajectory_hash("LoaderGym/R520S-Dig-v6", address)
    assert trajectory_hash("LoaderGym/ST14-Dig-v1", address) != trajectory_hash("LoaderGym/ST14-Dig-v2", address)
