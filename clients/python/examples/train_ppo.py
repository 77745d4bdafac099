"""Trains a PPO agent with stable-baselines3's default hyperparameters on the ST14
dig task with the v2 ids' settings (observations scaled onto [-1, 1] by the server,
the payload reward paid as material is captured), through the SB3 VecEnv adapter
(8 envs in one server handle), and compares it with the built-in ALC on seeds
100-109.
Needs `pip install stable-baselines3` (brings PyTorch).
`python clients/python/examples/train_ppo.py [TIMESTEPS]`."""

import sys
import time

import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback

from loader_gym import V2, Connection, LoaderGymEnv, SB3VecEnv

SEEDS = range(100, 110)


class Progress(BaseCallback):
    """Prints, after each rollout, the mean return and weighed payload of the
    episodes that ended in it and the policy's action noise."""

    def _on_training_start(self):
        self.returns, self.payloads = [], []

    def _on_step(self):
        for info in self.locals["infos"]:
            if "episode" in info:
                self.returns.append(info["episode"]["r"])
                self.payloads.append(info["payload_weighed_kg"] or 0.0)
        return True

    def _on_rollout_end(self):
        if self.returns:
            std = float(np.exp(self.model.policy.log_std.detach().numpy()).mean())
            print(f"steps {self.num_timesteps}: {len(self.returns)} digs, mean return {np.mean(self.returns):.2f}, payload {np.mean(self.payloads):.0f} kg, action std {std:.2f}", flush=True)
        self.returns, self.payloads = [], []


def dig(env, seed, act):
    obs, info = env.reset(seed=seed)
    while True:
        obs, _, term, trunc, info = env.step(act(obs, info))
        if term or trunc:
            return info


def main():
    steps = int(sys.argv[1]) if len(sys.argv) > 1 else 300_000
    conn = Connection()
    # The v2 ids' settings: scaled observations, the payload reward paid as captured.
    venv = SB3VecEnv(8, "st14", address=conn.address, seed=1, **V2)
    model = PPO("MlpPolicy", venv, verbose=0, seed=1)
    t0 = time.time()
    model.learn(total_timesteps=steps, callback=Progress())
    print(f"trained {steps} steps in {time.time() - t0:.0f} s")
    env = LoaderGymEnv("st14", address=conn.address, **V2)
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
