"""Throughput of a Ray Tune search over Evaluate on a local cluster of two simulated
nodes (1 CPU each): one server per node (`loader_gym.ray`) against one server per
trial (each trial starts its own embedded `loader-gym serve`), trial actors reused
(`reuse_actors=True`: without it Ray starts a process per trial, about 1 trial/s
here whatever the trial does), with a trial that
does nothing as the floor (Ray Tune's own cost per trial). Alternating rounds in
one run; trials per second per round, the median and range, and the median of the
per-round ratios.

`python clients/python/bench_ray.py [ROUNDS] [TRIALS] [EPISODES]` (defaults 3, 16, 10)."""

import os
import statistics
import sys
import tempfile
import time

import ray
from ray import tune
from ray.cluster_utils import Cluster

import loader_gym.ray as lgr
from loader_gym import evaluate


def per_trial_server(episodes):
    def own_server(config):
        # connection=None: evaluate starts and stops an embedded server of its own.
        result = evaluate(dict(config), policy="case3", episodes=episodes, connection=None)
        tune.report(lgr.summary(result))

    return own_server


def noop(config):
    tune.report({"score": float(config["target"]) * 1e-7})


@ray.remote(num_cpus=1)
def connect_and_evaluate(rounds, episodes):
    """Inside one Ray worker: per round, the node's server looked up and connected
    then one Evaluate, against an embedded server started then one Evaluate
    (alternating); seconds per round of each."""
    from loader_gym import Connection

    node, own = [], []
    for _ in range(rounds):
        t0 = time.perf_counter()
        with lgr.connection() as conn:
            evaluate({}, policy="case3", episodes=episodes, connection=conn)
        node.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        with Connection() as conn:
            evaluate({}, policy="case3", episodes=episodes, connection=conn)
        own.append(time.perf_counter() - t0)
    return node, own


def fit(trainable, trials):
    space = {"target": tune.uniform(8.5e6, 12e6), "kp": tune.loguniform(0.5e-9, 2.5e-9)}
    tuner = tune.Tuner(
        trainable,
        param_space=space,
        tune_config=tune.TuneConfig(num_samples=trials, metric="score", mode="max", reuse_actors=True),
        run_config=tune.RunConfig(storage_path=tempfile.mkdtemp(prefix="lg-bench-"), verbose=0),
    )
    t0 = time.perf_counter()
    results = tuner.fit()
    elapsed = time.perf_counter() - t0
    assert results.num_errors == 0 and len(results) == trials
    return trials / elapsed


def main():
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    trials = int(sys.argv[2]) if len(sys.argv) > 2 else 16
    episodes = int(sys.argv[3]) if len(sys.argv) > 3 else 10
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False})
    cluster.add_node(num_cpus=1)
    cluster.wait_for_nodes()
    ray.init(address=cluster.address, logging_level="ERROR", log_to_driver=False)
    arms = {"floor (no-op trial)": noop, "one server per node": lgr.trainable(policy="case3", episodes=episodes), "one server per trial": per_trial_server(episodes)}
    rates = {k: [] for k in arms}
    try:
        with lgr.serve():
            for _ in range(rounds):
                for name, trainable in arms.items():
                    rates[name].append(fit(trainable, trials))
            node, own = ray.get(connect_and_evaluate.remote(30, episodes))
    finally:
        ray.shutdown()
        cluster.shutdown()
    print(f"\nRay Tune on 2 simulated nodes (1 CPU each), {trials} trials of {episodes} ST14 Case 3 digs, {rounds} alternating rounds; host load {os.getloadavg()[0]:.2f}")
    print("| arm | trials/s, median (min-max) over rounds |")
    print("|---|---|")
    for name, r in rates.items():
        print(f"| {name} | {statistics.median(r):.2f} ({min(r):.2f}-{max(r):.2f}) |")
    ratio = [a / b for a, b in zip(rates["one server per node"], rates["one server per trial"])]
    floor = [a / b for a, b in zip(rates["one server per node"], rates["floor (no-op trial)"])]
    print(f"per node / per trial: median of per-round ratios {statistics.median(ratio):.2f} ({min(ratio):.2f}-{max(ratio):.2f})")
    print(f"per node / floor: {statistics.median(floor):.2f} ({min(floor):.2f}-{max(floor):.2f})")
    ms = lambda r: f"{statistics.median(r) * 1e3:.1f} ({min(r) * 1e3:.1f}-{max(r) * 1e3:.1f})"  # noqa: E731
    print(f"\nin one worker, 30 alternating rounds, ms per connect + one Evaluate of {episodes} digs, median (min-max):")
    print(f"| node's server (lookup + connect) | {ms(node)} |")
    print(f"| own embedded server (start + connect + stop) | {ms(own)} |")


if __name__ == "__main__":
    main()
