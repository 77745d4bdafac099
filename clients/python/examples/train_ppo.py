"""Trains a PPO agent with stable-baselines3's default hyperparameters on the ST14
dig task with the v3 ids' settings (observations scaled onto [-1, 1] by the server,
the payload reward paid as material is captured), through the SB3 VecEnv adapter
(8 envs in one server handle), and compares it with the built-in ALC under the
evaluation protocol (`loader_gym.compare`: 100 seeds, paired bootstrap intervals,
a report folder in REPORTS/ppo_vs_alc).
Needs `pip install stable-baselines3` (brings PyTorch).
`python clients/python/examples/train_ppo.py [TIMESTEPS] [REPORTS]`."""

import pathlib
import sys
import time

import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback

import loader_gym
from loader_gym import Connection, SB3VecEnv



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


def main():
    steps = int(sys.argv[1]) if len(sys.argv) > 1 else 300_000
    out = pathlib.Path(sys.argv[2] if len(sys.argv) > 2 else "reports")
    conn = Connection()
    # The v3 ids' settings: scaled observations, the payload reward paid as captured,
    # the ALC given 30 s to reach the weighing pose.
    venv = SB3VecEnv(8, "st14", address=conn.address, seed=1)
    model = PPO("MlpPolicy", venv, verbose=0, seed=1)
    t0 = time.time()
    model.learn(total_timesteps=steps, callback=Progress())
    print(f"trained {steps} steps in {time.time() - t0:.0f} s")
    model.save(out / "ppo_st14")
    # Under the evaluation protocol: the agent and the ALC on the same 100 seeds.
    summary = loader_gym.compare(model, f"LoaderGym/ST14-Dig-v{loader_gym.REVISION}", out=out / "ppo_vs_alc", label="PPO", address=conn.address)
    print(open(summary["report"]).read())
    venv.close()
    conn.close()


if __name__ == "__main__":
    main()
