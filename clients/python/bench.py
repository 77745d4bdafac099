"""Env-steps per second from Python over gRPC: one env, and vector envs of 16, 64
and 256 (ST14 dig task); then the time of one rgb_array frame (`env.render()`, the
Render RPC and the array) mid-dig, median and range over 5 rounds of 50 frames.
`python clients/python/bench.py [ADDRESS]`."""

import sys
import time

import numpy as np

from loader_gym import Connection, LoaderGymEnv, LoaderGymVectorEnv


def rate(step, n_envs, seconds=3.0):
    step()
    t0, k = time.perf_counter(), 0
    while time.perf_counter() - t0 < seconds:
        step()
        k += 1
    return k * n_envs / (time.perf_counter() - t0)


def main():
    conn = Connection(sys.argv[1] if len(sys.argv) > 1 else None)
    env = LoaderGymEnv("st14", address=conn.address, episode_time_limit_s=3600.0)
    env.reset(seed=1)
    a = np.array([0.3], dtype=np.float32)

    def single():
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()

    rows = [("single env (gymnasium.Env)", 1, rate(single, 1))]
    env.close()
    for n in (16, 64, 256):
        v = LoaderGymVectorEnv(n, "st14", address=conn.address)
        v.reset(seed=1)
        acts = np.full((n, 1), 0.3, dtype=np.float32)
        rows.append((f"vector env, {n} envs", n, rate(lambda: v.step(acts), n)))
        v.close()
    print("| env | envs | env-steps/s |")
    print("|---|---|---|")
    for name, n, r in rows:
        print(f"| {name} | {n} | {r:,.0f} |")
    print("\n| frame | size | ms per frame, median (min-max) over rounds |")
    print("|---|---|---|")
    for machine, pile, size in (("st14", "reduced", (480, 240)), ("st14", "reduced", (960, 480)), ("r520s", "reduced", (480, 240)), ("st14", "rocks", (480, 240))):
        e = LoaderGymEnv(machine, address=conn.address, pile_model=pile, render_mode="rgb_array", render_size=size)
        obs, info = e.reset(seed=1)
        for _ in range(25):  # into the pile
            obs, _, term, trunc, info = e.step(info["baseline_action"])
            if term or trunc:
                break
        rounds = []
        for _ in range(5):
            t0 = time.perf_counter()
            for _ in range(50):
                e.render()
            rounds.append((time.perf_counter() - t0) / 50 * 1e3)
        rounds.sort()
        print(f"| {machine} {pile} | {size[0]}x{size[1]} | {rounds[2]:.2f} ({rounds[0]:.2f}-{rounds[-1]:.2f}) |")
        e.close()
    conn.close()


if __name__ == "__main__":
    main()
