"""RLlib PPO on the ST14 dig task (LoaderGym/ST14-Dig-v6) with two env runners, each
stepping its 8 envs as one batched handle on its node's loader-gym server
(`loader_gym.ray`), for a few iterations; prints per iteration the mean episode
return, the env steps sampled and the servers in use.

Needs torch and RLlib: `pip install './clients/python[ray]' 'ray[rllib]' torch`.
`python clients/python/examples/rllib_ppo.py [ITERATIONS] [ADDRESS] [--kill-server]`
(ADDRESS: an existing Ray cluster, e.g. "auto" after `ray start --head`; "local" or
none: a local one). `--kill-server` kills the server and its actor's process
(SIGKILL) after the second iteration, to show the env runners recovering: the actor
is restarted by Ray with a new server, the runners recreate their envs on it."""

import os
import signal
import sys
import time

import ray
from ray.rllib.algorithms.ppo import PPOConfig

import loader_gym.ray as lgr
from loader_gym import Connection
from loadergym.v3 import loadergym_pb2 as pb


def main():
    args = [a for a in sys.argv[1:] if a != "--kill-server"]
    kill = "--kill-server" in sys.argv
    iterations = int(args[0]) if args else 3
    address = args[1] if len(args) > 1 and args[1] != "local" else None
    ray.init(address=address, logging_level="ERROR", log_to_driver=False)
    servers = lgr.serve()
    name = lgr.register_rllib()
    config = (
        PPOConfig()
        .environment(name, env_config={"env_id": "LoaderGym/ST14-Dig-v6"})
        .env_runners(num_env_runners=2, num_envs_per_env_runner=8, gym_env_vectorize_mode="vector_entry_point", num_cpus_per_env_runner=0.5)
        .training(train_batch_size_per_learner=4000, minibatch_size=500, num_epochs=4)
        .fault_tolerance(restart_failed_sub_environments=True)
        .debugging(seed=0)
    )
    algo = config.build_algo()
    try:
        for i in range(iterations):
            t0 = time.perf_counter()
            result = algo.train()
            runners = result["env_runners"]
            print(
                f"iteration {i + 1}: mean episode return {runners.get('episode_return_mean', float('nan')):.1f}, "
                f"episodes {runners.get('num_episodes', 0)}, env steps sampled {runners.get('num_env_steps_sampled', 0)} "
                f"(lifetime {runners.get('num_env_steps_sampled_lifetime', 0)}), {time.perf_counter() - t0:.1f} s"
            )
            if kill and i == 1:
                for s in servers.info():
                    print(f"killing the server (pid {s['pid']}) and its actor (pid {s['actor_pid']})")
                    os.kill(s["pid"], signal.SIGKILL)
                    os.kill(s["actor_pid"], signal.SIGKILL)
        for s in servers.info():
            with Connection(s["address"]) as conn:
                load = conn.stub.GetServerInfo(pb.GetServerInfoRequest())
            print(f"server on node {s['node_id'][:8]} at {s['address']} (pid {s['pid']}): {load.live_handles} handles, {load.live_envs} envs")
    finally:
        algo.stop()
        servers.stop()
        ray.shutdown()


if __name__ == "__main__":
    main()
