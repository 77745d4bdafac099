"""Trains a PPO agent with stable-baselines3 on the ST14 dig task through the
SB3 VecEnv adapter (one server handle, no subprocess per env), and compares it with
the built-in ALC. Needs `pip install stable-baselines3` (brings PyTorch).
`python clients/python/examples/train_ppo.py [TIMESTEPS]`."""

import sys

import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecNormalize

from loader_gym import Connection, LoaderGymEnv, SB3VecEnv


def main():
    steps = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
    conn = Connection()
    # Observations span pascals to metres: normalise them (rewards are already O(1)).
    venv = VecNormalize(SB3VecEnv(16, "st14", address=conn.address, seed=1), norm_reward=False)
    model = PPO("MlpPolicy", venv, n_steps=256, batch_size=1024, verbose=0, seed=1)
    model.learn(total_timesteps=steps)
    venv.training = False
    env = LoaderGymEnv("st14", address=conn.address)
    payload_agent, payload_alc = [], []
    for seed in range(100, 110):
        obs, info = env.reset(seed=seed)
        while True:
            action, _ = model.predict(venv.normalize_obs(obs), deterministic=True)
            obs, _, term, trunc, info = env.step(action)
            if term or trunc:
                payload_agent.append(info["payload_weighed_kg"] or 0.0)
                break
        obs, info = env.reset(seed=seed)
        while True:
            obs, _, term, trunc, info = env.step(info["baseline_action"])
            if term or trunc:
                payload_alc.append(info["payload_weighed_kg"] or 0.0)
                break
    print(f"PPO agent: {np.mean(payload_agent):.0f} kg; built-in ALC on the same seeds: {np.mean(payload_alc):.0f} kg")
    env.close()
    venv.close()
    conn.close()


if __name__ == "__main__":
    main()
