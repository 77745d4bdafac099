"""Env-steps per second from Python over gRPC: one env, and vector envs of 16, 64
and 256 (ST14 dig task). `python clients/python/bench.py [ADDRESS]`."""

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
    conn.close()


if __name__ == "__main__":
    main()
