"""Tunes the ST14 Case 3 ALC's target force and admittance gain with Ray Tune and
Optuna's TPE sampler (through Tune's OptunaSearch) over Evaluate, each trial on its
node's loader-gym server (`loader_gym.ray`): 10 seeded digs per trial, the
evaluation protocol's score (productivity, t/h) maximised, a failed trial retried twice. Prints
the preset's score, the best trial and where the trials ran.

Needs `pip install './clients/python[ray]' optuna`.
`python clients/python/examples/tune_ray.py [TRIALS] [ADDRESS]` (ADDRESS: an existing
Ray cluster, e.g. "auto" after `ray start --head`; default a local one)."""

import collections
import sys
import tempfile

import optuna
import ray
from ray import tune
from ray.tune.search.optuna import OptunaSearch

import loader_gym.ray as lgr
from loader_gym import evaluate, score


@ray.remote(num_cpus=0)
def preset_score(episodes):
    with lgr.connection() as conn:
        return score(evaluate({}, policy="case3", episodes=episodes, connection=conn))


def main():
    trials = int(sys.argv[1]) if len(sys.argv) > 1 else 32
    ray.init(address=sys.argv[2] if len(sys.argv) > 2 else None, logging_level="ERROR", log_to_driver=False)
    with lgr.serve() as servers:
        preset = ray.get(preset_score.remote(10))
        search = OptunaSearch(sampler=optuna.samplers.TPESampler(seed=0), metric="score", mode="max")
        tuner = tune.Tuner(
            lgr.trainable(machine="st14", pile="drift165_granite", policy="case3", episodes=10, seed=1),
            param_space={"target": tune.uniform(8.5e6, 12e6), "kp": tune.loguniform(0.5e-9, 2.5e-9)},
            tune_config=tune.TuneConfig(search_alg=search, num_samples=trials, metric="score", mode="max", reuse_actors=True),
            run_config=tune.RunConfig(storage_path=tempfile.mkdtemp(prefix="loader-gym-tune-"), verbose=0, failure_config=tune.FailureConfig(max_failures=2)),
        )
        results = tuner.fit()
        best = results.get_best_result()
        m, c = best.metrics, best.config
        print(f"preset (target 10 MN, kA 1e-3 (m/s)/MN): score {preset:.1f} t/h")
        print(f"best of {len(results)} trials: score {m['score']:.1f} t/h at target {c['target'] / 1e6:.2f} MN, kA {c['kp'] * 1e6:.5f} (m/s)/MN; td {m['td']:.2f} s, Md {m['Md'] / 1000:.2f} t, success {m['success']:.0%}")
        where = collections.Counter(results.get_dataframe()["server"])
        print(f"trials per server: {dict(where)}; servers: {[(s['node_id'][:8], s['address']) for s in servers.info()]}")
    ray.shutdown()


if __name__ == "__main__":
    main()
