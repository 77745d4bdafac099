"""loader_gym.ray on a local Ray cluster of two simulated nodes (1 CPU each, one
machine): one server per node, a Tune search over Evaluate, a killed server replaced
mid-run, nothing left when Ray shuts down, and the RLlib env creator's batched,
seeded envs (without RLlib, which needs torch: its creator is called as RLlib calls
it)."""

import os
import signal
import tempfile
import threading
import time

import numpy as np
import optuna
import pytest
import ray
from ray import tune
from ray.cluster_utils import Cluster
from ray.tune.search.optuna import OptunaSearch

import loader_gym.ray as lgr
from loader_gym import evaluate, score
from lifetime import alive


def _start_cluster():
    c = Cluster(initialize_head=False)
    try:
        c.add_node(num_cpus=1, include_dashboard=False)
        c.add_node(num_cpus=1)
        c.wait_for_nodes()
    except Exception:
        c.shutdown()
        raise
    return c


@pytest.fixture(scope="module")
def cluster():
    # Ray gives a starting node 30 s to register and its GCS server a while to write
    # its port file (its own constants); on a busy 2-core CI machine each was once
    # missed ("The current node timed out during startup", "Timed out waiting for
    # file .../gcs_server_port_...") and every test here errored. A second start is
    # Ray's, not ours.
    try:
        c = _start_cluster()
    except Exception as e:  # noqa: BLE001
        if "timed out during startup" not in str(e) and "Timed out waiting for file" not in str(e):
            raise
        c = _start_cluster()
    yield c
    c.shutdown()


@pytest.fixture
def ray_job(cluster):
    ray.init(address=cluster.address, logging_level="ERROR", log_to_driver=False)
    yield cluster
    ray.shutdown()


def gone(pids, timeout_s=15.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if not any(alive(p) for p in pids):
            return True
        time.sleep(0.1)
    return False


def cpu_ticks(pid: int) -> int:
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return int(fields[11]) + int(fields[12])  # utime + stime


@ray.remote(num_cpus=0)
def node_and_address():
    return ray.get_runtime_context().get_node_id(), lgr.node_address()


def nodes():
    return sorted(n["NodeID"] for n in ray.nodes() if n["Alive"])


def tuner(trainable, param_space, samples, search_alg=None, reuse_actors=False, max_failures=3, scheduler=None):
    return tune.Tuner(
        trainable,
        param_space=param_space,
        tune_config=tune.TuneConfig(search_alg=search_alg, scheduler=scheduler, num_samples=samples, metric="score", mode="max", reuse_actors=reuse_actors),
        run_config=tune.RunConfig(storage_path=tempfile.mkdtemp(prefix="lg-tune-"), verbose=0, failure_config=tune.FailureConfig(max_failures=max_failures)),
    )


def test_one_server_per_node_and_a_tune_search_improves_on_the_preset(ray_job):
    with lgr.serve() as servers:
        info = servers.info()
        assert sorted(s["node_id"] for s in info) == nodes() and len(info) == 2
        assert len({s["pid"] for s in info}) == 2 and all(s["address"].startswith("127.0.0.1:") for s in info)
        # Each node's lookups answer with that node's own server.
        by_node = {s["node_id"]: s["address"] for s in info}
        for node_id, address in ray.get([node_and_address.options(scheduling_strategy=ray.util.scheduling_strategies.NodeAffinitySchedulingStrategy(n, soft=False)).remote() for n in nodes()]):
            assert by_node[node_id] == address

        preset = score(evaluate({}, policy="case3", episodes=10, connection=None))
        space = {"target": tune.uniform(8.5e6, 12e6), "kp": tune.loguniform(0.5e-9, 2.5e-9)}
        search = OptunaSearch(sampler=optuna.samplers.TPESampler(seed=0), metric="score", mode="max")
        results = tuner(lgr.trainable(policy="case3", episodes=10), space, 16, search).fit()
        assert len(results) == 16 and results.num_errors == 0
        best = results.get_best_result()
        assert best.metrics["score"] > preset, (best.metrics, preset)
        assert set(best.metrics) >= set(lgr.METRICS) and best.metrics["digs"] == 10
        # The trials ran on both nodes, each on its node's one server.
        df = results.get_dataframe()
        assert set(df["node_id"]) == set(nodes())
        assert set(df["server"]) == set(by_node.values())
        assert sorted(s["pid"] for s in servers.info()) == sorted(s["pid"] for s in info)
        pids = [p for s in info for p in (s["pid"], s["actor_pid"])]
    assert gone(pids), "servers or their actors outlived servers.stop()"


def test_reports_as_digs_stream_in_let_asha_stop_poor_trials_early(ray_job):
    from ray.tune.schedulers import ASHAScheduler
    from ray.tune.search import BasicVariantGenerator

    with lgr.serve():
        preset = score(evaluate({}, policy="case3", episodes=12, connection=None))
        asha = ASHAScheduler(time_attr="training_iteration", max_t=3, grace_period=1, reduction_factor=2)
        space = {"target": tune.uniform(8.5e6, 12e6), "kp": tune.loguniform(0.5e-9, 2.5e-9)}
        trainable = lgr.trainable(policy="case3", episodes=12, report_every=4)
        results = tuner(trainable, space, 12, BasicVariantGenerator(random_state=0), reuse_actors=True, max_failures=0, scheduler=asha).fit()
        assert results.num_errors == 0 and len(results) == 12
        iterations = [r.metrics["training_iteration"] for r in results]
        assert min(iterations) < 3 and max(iterations) == 3, iterations
        # Each report covers the digs so far: 4, 8, 12.
        full = next(r for r in results if r.metrics["training_iteration"] == 3)
        assert list(full.metrics_dataframe["digs"]) == [4, 8, 12]
        # A finished trial's last report is the whole evaluation of its config.
        again = lgr.summary(evaluate(full.config, policy="case3", episodes=12, connection=None))
        assert full.metrics["score"] == again["score"] and full.metrics["Md"] == again["Md"]
        assert results.get_best_result(scope="last").metrics["score"] > preset


def test_a_killed_server_is_replaced_and_its_trial_completes(ray_job):
    with lgr.serve() as servers:
        before = {s["node_id"]: s for s in servers.info()}
        trials = tuner(lgr.trainable(policy="case3", episodes=2500), {"target": 11e6}, 2)
        run = {}
        fit = threading.Thread(target=lambda: run.setdefault("results", trials.fit()))
        fit.start()
        # Kill a server (and its actor's process) once it is evaluating a trial.
        start = {n: cpu_ticks(s["pid"]) for n, s in before.items()}
        victim = None
        deadline = time.monotonic() + 120.0
        while victim is None and time.monotonic() < deadline and fit.is_alive():
            for n, s in before.items():
                if cpu_ticks(s["pid"]) - start[n] >= 20:  # 0.2 s of CPU: mid-evaluation
                    victim = s
                    break
            time.sleep(0.02)
        assert victim is not None, "no server ever started evaluating"
        os.kill(victim["pid"], signal.SIGKILL)
        os.kill(victim["actor_pid"], signal.SIGKILL)
        fit.join(timeout=300.0)
        assert not fit.is_alive()
        results = run["results"]
        assert results.num_errors == 0 and len(results) == 2
        assert all(r.metrics["digs"] == 2500 and r.metrics["success"] > 0.5 for r in results)
        # The killed node got a new actor process and a new server, which served the retry.
        after = {s["node_id"]: s for s in servers.info()}
        assert set(after) == set(before)
        new = after[victim["node_id"]]
        assert new["actor_pid"] != victim["actor_pid"] and new["pid"] != victim["pid"]
        assert not alive(victim["pid"]) and not alive(victim["actor_pid"])
        assert victim["node_id"] in set(results.get_dataframe()["node_id"])
        assert new["address"] in set(results.get_dataframe()["server"])
        # The other node's server was left alone.
        other = next(n for n in before if n != victim["node_id"])
        assert after[other]["pid"] == before[other]["pid"]


def test_a_node_that_joins_later_gets_its_own_server_and_one_that_leaves_is_forgotten(ray_job):
    with lgr.serve() as servers:
        assert len(servers.info()) == 2
        before = set(nodes())
        node = ray_job.add_node(num_cpus=1)
        ray_job.wait_for_nodes()
        (joined,) = set(nodes()) - before
        pin = ray.util.scheduling_strategies.NodeAffinitySchedulingStrategy(joined, soft=False)
        node_id, address = ray.get(node_and_address.options(scheduling_strategy=pin).remote())
        info = {s["node_id"]: s for s in servers.info()}
        assert node_id == joined and set(info) == set(nodes()) and info[joined]["address"] == address
        ray_job.remove_node(node)
        deadline = time.monotonic() + 30.0
        while joined in nodes() and time.monotonic() < deadline:
            time.sleep(0.2)
        assert joined not in nodes()
        # The servers of the nodes still there answer; the departed one is dropped.
        assert {s["node_id"] for s in servers.info()} == before
        assert gone([info[joined]["pid"]])


def test_a_dead_server_under_a_live_actor_is_restarted_on_lookup(ray_job):
    with lgr.serve() as servers:
        info = servers.info()[0]
        os.kill(info["pid"], signal.SIGKILL)
        assert gone([info["pid"]])
        again = ray.get(servers.actor(info["node_id"]).info.remote())
        assert again["actor_pid"] == info["actor_pid"] and again["pid"] != info["pid"] and again["started"] == 2
        r = ray.get(remote_evaluate.options(scheduling_strategy=ray.util.scheduling_strategies.NodeAffinitySchedulingStrategy(info["node_id"], soft=False)).remote())
        assert r == again["address"]


@ray.remote(num_cpus=0)
def remote_evaluate():
    with lgr.connection() as conn:
        assert evaluate({}, episodes=2, connection=conn)["success"].all()
        return conn.address


def test_nothing_is_left_when_the_ray_job_ends_without_a_stop(cluster):
    ray.init(address=cluster.address, logging_level="ERROR", log_to_driver=False)
    try:
        pids = [p for s in lgr.serve().info() for p in (s["pid"], s["actor_pid"])]
        assert all(alive(p) for p in pids)
    finally:
        ray.shutdown()  # the job ends: its registry, the server actors and their servers go
    assert gone(pids, timeout_s=30.0), [p for p in pids if alive(p)]


def test_lookups_need_serve_and_a_connected_ray(cluster):
    with pytest.raises(RuntimeError, match=r"ray.init"):
        lgr.serve()
    ray.init(address=cluster.address, logging_level="ERROR", log_to_driver=False)
    try:
        with pytest.raises(RuntimeError, match=r"loader_gym.ray.serve\(\)"):
            lgr.node_address()
    finally:
        ray.shutdown()


def test_rllib_creator_batches_a_runners_envs_under_one_handle_with_distinct_seeds(ray_job):
    with lgr.serve():
        (obs1, seeds1, load1), (obs2, seeds2, load2) = [ray.get(rllib_runner_envs.remote(w, 4)) for w in (1, 2)]
        again, _, _ = ray.get(rllib_runner_envs.remote(1, 4))
    # A runner's 4 envs are one handle on its node's server.
    assert load1 == (1, 4) and load2 == (1, 4)
    assert seeds1 == [4, 5, 6, 7] and seeds2 == [8, 9, 10, 11]
    # The same runner and seed give the same piles; other runners dig others.
    np.testing.assert_array_equal(obs1, again)
    assert not np.array_equal(obs1, obs2)


@ray.remote(num_cpus=0)
def rllib_runner_envs(worker_index: int, num_envs: int):
    """What RLlib's env runner does with `gym_env_vectorize_mode="vector_entry_point"`:
    calls the creator with env_config | {"num_envs": n}, then resets with
    config.seed + worker_index (config.seed = 0 here)."""
    import gymnasium as gym
    from loadergym.v3 import loadergym_pb2 as pb

    from loader_gym.connection import call

    env = gym.make_vec("loader_gym.ray.rllib:LoaderGym-v0", num_envs=num_envs, vectorization_mode="vector_entry_point", env_id="LoaderGym/ST14-Dig-v4")
    try:
        seen = []
        inner = env.unwrapped
        original = inner._b.reset
        inner._b.reset = lambda seed, mask: (seen.append(seed), original(seed, mask))[1]
        obs, _ = env.reset(seed=0 + worker_index)
        env.step(env.action_space.sample() * 0.0)
        with lgr.connection() as probe:
            info = call(probe.stub.GetServerInfo, pb.GetServerInfoRequest())
        return obs, [seen[0] + i for i in range(num_envs)], (info.live_handles, info.live_envs)
    finally:
        env.close()


def test_bad_arguments_are_refused_naming_the_field(ray_job):
    with pytest.raises(ValueError, match=r"episodes = 0: allowed a whole number from 1"):
        lgr.trainable(episodes=0)
    with lgr.serve():
        for config, needle in (
            ({"env_id": "CartPole-v1"}, r"env_config\['env_id'\] = 'CartPole-v1': allowed a loader-gym id"),
            ({"env_id": "LoaderGym/Nope-v9"}, r"env_config\['env_id'\] = 'LoaderGym/Nope-v9': allowed a registered loader-gym id"),
            ({"address": "10.0.0.1:1"}, r"env_config\['address'\]: not allowed"),
            ({"episode_time_limit_s": -1.0}, r"episode_time_limit_s"),
        ):
            with pytest.raises(Exception, match=needle):
                ray.get(make_env_remote.remote({**config, "num_envs": 2}))
        # A trial with a parameter out of range errors with the server's message; the search goes on.
        results = tuner(lgr.trainable(episodes=2), {"kp": tune.grid_search([5.0, 2e-9])}, 1, max_failures=0).fit()
        assert results.num_errors == 1 and len(results) == 2
        assert 'params["kp"]: "law.law.kp" = 5 is invalid: allowed a finite number in (0, 1]' in str(results.errors[0]), results.errors[0]
        assert max(r.metrics.get("score", 0.0) for r in results if r.error is None) > 0.5


@ray.remote(num_cpus=0)
def make_env_remote(config):
    env = lgr.make_env(config)
    env.close()
