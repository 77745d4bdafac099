"""Trains a PPO agent with stable-baselines3's default hyperparameters on the ST14
dig task, observations scaled onto [-1, 1] by the server (`observation_scaling=
"scaled"`, the v2 ids' default), through the SB3 VecEnv adapter (8 envs in one
server handle), and compares it with the built-in ALC on seeds 100-109.
Needs `pip install stable-baselines3` (brings PyTorch).
`python clients/python/examples/train_ppo.py [TIMESTEPS]`."""

import sys
import time

import numpy as np
from stable_baselines3 import PPO

from loader_gym import Connection, LoaderGymEnv, SB3VecEnv

SEEDS = range(100, 110)


def dig(env, seed, act):
    obs, info = env.reset(seed=seed)
    while True:
        obs, _, term, trunc, info = env.step(act(obs, info))
        if term or trunc:
            return info


def main():
    steps = int(sys.argv[1]) if len(sys.argv) > 1 else 300_000
    conn = Connection()
    venv = SB3VecEnv(8, "st14", address=conn.address, seed=1, observation_scaling="scaled")
    model = PPO("MlpPolicy", venv, verbose=0, seed=1)
    t0 = time.time()
    model.learn(total_timesteps=steps)
    print(f"trained {steps} steps in {time.time() - t0:.0f} s")
    env = LoaderGymEnv("st14", address=conn.address, observation_scaling="scaled")
    print("| seed | PPO payload [kg] | PPO dig time [s] | PPO phase | ALC payload [kg] | ALC dig time [s] |")
    print("|---|---|---|---|---|---|")
    agent, alc = [], []
    for seed in SEEDS:
        a = dig(env, seed, lambda obs, info: model.predict(obs, deterministic=True)[0])
        b = dig(env, seed, lambda obs, info: info["baseline_action"])
        agent.append(a["payload_weighed_kg"] or 0.0)
        alc.append(b["payload_weighed_kg"] or 0.0)
        fmt = lambda v: "-" if v is None else f"{v:.1f}"  # noqa: E731
        print(f"| {seed} | {agent[-1]:.0f} | {fmt(a['dig_time_s'])} | {a['phase']} {a['failure']} | {alc[-1]:.0f} | {fmt(b['dig_time_s'])} |")
    print(f"\nmean weighed payload, failures as 0: PPO {np.mean(agent):.0f} kg, ALC {np.mean(alc):.0f} kg (seeds {SEEDS.start}-{SEEDS.stop - 1})")
    env.close()
    venv.close()
    conn.close()


if __name__ == "__main__":
    main()
