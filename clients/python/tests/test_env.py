"""The Gymnasium env against a real server."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import loader_gym
from loader_gym import LoaderGymEnv, LoaderGymError


def test_check_env_passes_without_warnings(address):
    # The latest revision (the R520S's at its 4 ms step), and revision 1's raw
    # observations.
    for machine, settings in (("st14", {}), ("r520s", {}), ("st14", {"revision": 1})):
        env = LoaderGymEnv(machine, address=address, **settings)
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            check_env(env, skip_render_check=True)
        assert not [x for x in w if issubclass(x.category, UserWarning)], (machine, [str(x.message) for x in w])
        env.close()
        env.close()  # safe twice


def test_gymnasium_make_with_registered_ids(address):
    env = gym.make("LoaderGym/R520S-Dig-v6", address=address)
    obs, info = env.reset(seed=3)
    assert obs.dtype == np.float32 and obs.shape == env.observation_space.shape
    assert info["phase"] == "dig"
    env.close()


def test_seeded_resets_repeat_and_unseeded_resets_continue(address):
    env = LoaderGymEnv("st14", address=address)
    a, _ = env.reset(seed=123)
    a2, _ = env.reset()
    b, _ = env.reset(seed=123)
    b2, _ = env.reset()
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a2, b2)
    assert not np.array_equal(a, a2)
    env.close()


def test_an_episode_ends_with_dig_efficiency_in_the_info(address):
    env = LoaderGymEnv("st14", address=address)
    obs, info = env.reset(seed=5)
    action = info["baseline_action"]
    for _ in range(2000):
        obs, reward, terminated, truncated, info = env.step(action)
        assert isinstance(reward, float) and terminated is not None
        if terminated or truncated:
            break
        action = info["baseline_action"]
    assert terminated and info["phase"] == "done"
    assert info["payload_weighed_kg"] > 10_000 and info["dig_time_s"] > 3
    env.close()


def test_server_errors_surface_with_the_servers_message(address):
    env = LoaderGymEnv("st14", address=address)
    env.reset(seed=1)
    with pytest.raises(LoaderGymError) as e:
        env.step(np.array([1.5], dtype=np.float32))
    assert e.value.code.name == "INVALID_ARGUMENT"
    assert "actions[0]" in e.value.message and "[-1, 1]" in e.value.message
    env.close()
    with pytest.raises(LoaderGymError) as e:
        LoaderGymEnv("cat950", address=address)
    assert "config.machine" in e.value.message and "r520s, st14" in e.value.message


def test_missing_unreachable_and_foreign_servers_raise_clear_exceptions(monkeypatch):
    with pytest.raises(loader_gym.ServerUnavailable) as e:
        loader_gym.Connection("127.0.0.1:9", connect_timeout_s=0.5)
    assert "127.0.0.1:9" in str(e.value)
    monkeypatch.setenv("LOADER_GYM_BIN", "/nonexistent/loader-gym")
    with pytest.raises(loader_gym.ServerNotFound):
        loader_gym.Connection()
    monkeypatch.undo()
    monkeypatch.setattr(loader_gym.connection, "PROTOCOL_VERSION", 99)
    with pytest.raises(loader_gym.ProtocolMismatch) as e:
        loader_gym.Connection()
    assert "protocol 3" in str(e.value)


def test_a_server_error_pickles_whole():
    import pickle

    import grpc

    e = loader_gym.LoaderGymError(grpc.StatusCode.INVALID_ARGUMENT, "kp = 5 is invalid", (3, 4))
    again = pickle.loads(pickle.dumps(e))
    assert (again.code, again.message, again.failed_send_env_ids, str(again)) == (e.code, e.message, (3, 4), str(e))


def test_the_embedded_server_starts_and_stops_with_the_env():
    env = LoaderGymEnv("r520s")
    proc = env._conn.process
    assert proc is not None and proc.poll() is None
    env.reset(seed=1)
    env.close()
    assert proc.poll() is not None


def test_the_rock_pile_is_selectable_and_seeded_like_the_reduced_pile(address):
    env = gym.make("LoaderGym/ST14-Rocks-Dig-v6", address=address)

    def run():
        obs, info = env.reset(seed=3)
        trajectory = [obs]
        for _ in range(30):
            obs, reward, terminated, truncated, info = env.step(info["baseline_action"])
            assert np.all(np.isfinite(obs)) and not truncated
            trajectory.append(obs)
        return np.array(trajectory)

    np.testing.assert_array_equal(run(), run())
    env.close()
    with pytest.raises(LoaderGymError, match="pile_model"):
        LoaderGymEnv("st14", address=address, pile_model="sand")


def test_variability_is_set_by_source_and_nominal_turns_it_off(address):
    nominal = LoaderGymEnv("r520s", address=address, nominal=True)
    a, _ = nominal.reset(seed=1)
    b, _ = nominal.reset(seed=2)
    np.testing.assert_array_equal(a, b)
    nominal.close()
    varied = LoaderGymEnv("r520s", address=address, floor_variability=(0.5, 2.0), spillage_variability=0.0)
    a, _ = varied.reset(seed=1)
    b, _ = varied.reset(seed=2)
    assert not np.array_equal(a, b)
    varied.close()
    with pytest.raises(LoaderGymError) as e:
        LoaderGymEnv("r520s", address=address, floor_variability=(0.0, 9.0))
    assert "floor_variability.max" in str(e.value) and "[0, 5]" in str(e.value)


def test_the_first_plant_version_is_no_longer_served(address):
    with pytest.warns(DeprecationWarning, match="v6"), pytest.raises(gym.error.DeprecatedEnv):
        gym.make("LoaderGym/ST14-Dig-v0", address=address)


def follow_the_alc(env_id, seed, address):
    """One dig by the ALC's own commands (info["baseline_action"]): the observations
    of every step, and the last info."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # v2 is out of date
        env = gym.make(env_id, address=address)
    obs, info = env.reset(seed=seed)
    seen = [obs]
    while True:
        obs, _, term, trunc, info = env.step(info["baseline_action"])
        seen.append(obs)
        if term or trunc:
            env.close()
            return np.array(seen), info


def test_v3_weighs_the_loads_whose_weighing_pose_v2_timed_out(address):
    # Evaluation seeds on which v2's ALC took over 15 s to its weighing pose.
    for seed in (1_000_017, 1_000_020):
        obs2, end2 = follow_the_alc("LoaderGym/ST14-Dig-v2", seed, address)
        obs3, end3 = follow_the_alc("LoaderGym/ST14-Dig-v3", seed, address)
        assert end2["failure"] == "lift capacity exceeded (lift capacity)" and end2["payload_weighed_kg"] is None
        assert end3["failure"] == "" and end3["payload_weighed_kg"] > 13_000, end3
        # The dig itself is the same; only the weighing after it (inside the last
        # step) differs.
        assert len(obs2) == len(obs3)
        np.testing.assert_array_equal(obs2[:-1], obs3[:-1])
        assert not np.array_equal(obs2[-1], obs3[-1])
        assert end3["time_s"] > end2["time_s"]


def assert_same_spaces(id_a, id_b, address):
    a, b = gym.make(id_a, address=address), gym.make(id_b, address=address)
    try:
        assert a.observation_space == b.observation_space and a.action_space == b.action_space, (id_a, id_b)
    finally:
        a.close()
        b.close()


FAMILIES = [f"{m}-{p}{t}" for m in ("ST14", "R520S") for p in ("", "Rocks-") for t in ("Dig", "Full")]


def test_every_family_has_one_id_per_revision_and_the_older_ones_warn(address):
    latest = loader_gym.Connection(address)
    try:
        assert latest.info.latest_revision == loader_gym.REVISION
        assert [r.number for r in latest.info.revisions] == list(range(1, loader_gym.REVISION + 1))
    finally:
        latest.close()
    for family in FAMILIES:
        versions = sorted(int(i.rsplit("-v", 1)[1]) for i in gym.registry if i.startswith(f"LoaderGym/{family}-v"))
        assert versions == list(range(1, loader_gym.REVISION + 1)), family
        for n in versions:
            assert gym.spec(f"LoaderGym/{family}-v{n}").kwargs["revision"] == n, family
    with pytest.warns(DeprecationWarning, match=f"ST14-Dig-v5 is out of date.*v{loader_gym.REVISION}"):
        gym.make("LoaderGym/ST14-Dig-v5", address=address).close()
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        env = gym.make(f"LoaderGym/ST14-Dig-v{loader_gym.REVISION}", address=address)
        assert (env.unwrapped.spec_pb.revision, list(env.unwrapped.spec_pb.overrides)) == (loader_gym.REVISION, [])
        env.close()


def test_no_revision_asked_is_the_latest_for_every_entry_point(address):
    revisions = []
    env = LoaderGymEnv("st14", address=address)
    revisions.append(env.spec_pb.revision)
    env.close()
    vec = loader_gym.LoaderGymVectorEnv(2, "r520s", address=address)
    revisions.append(vec.spec_pb.revision)
    vec.close()
    sb3 = loader_gym.SB3VecEnv(2, "st14", address=address)
    revisions.append(sb3.spec_pb.revision)
    sb3.close()
    assert revisions == [loader_gym.REVISION] * 3
    import inspect

    assert inspect.signature(loader_gym.compare).parameters["env_id"].default == f"LoaderGym/ST14-Dig-v{loader_gym.REVISION}"
    from loader_gym.ray import rllib

    assert rllib.DEFAULT_ID == f"LoaderGym/ST14-Dig-v{loader_gym.REVISION}"
    conn = loader_gym.Connection(address)
    try:
        latest = loader_gym.evaluate(episodes=2, machine="r520s", pile="queens_limestone", policy="case2", connection=conn)
        named = loader_gym.evaluate(episodes=2, machine="r520s", pile="queens_limestone", policy="case2", revision=loader_gym.REVISION, connection=conn)
        first = loader_gym.evaluate(episodes=2, machine="r520s", pile="queens_limestone", policy="case2", revision=1, connection=conn)
    finally:
        conn.close()
    np.testing.assert_array_equal(latest["payload_true_kg"], named["payload_true_kg"])
    assert not np.array_equal(latest["payload_true_kg"], first["payload_true_kg"])


def test_overrides_are_keywords_checked_by_field_and_named_in_the_spec(address):
    env = LoaderGymEnv("r520s", address=address, pressure_solve="bracketed")
    assert (env.spec_pb.revision, list(env.spec_pb.overrides)) == (loader_gym.REVISION, ["pressure_solve"])
    env.close()
    # The ALC's dig timeout: following the baseline with 1 s to dig, the dig times out.
    env = LoaderGymEnv("r520s", address=address, alc_dig_timeout_s=1.0)
    assert list(env.spec_pb.overrides) == ["alc_dig_timeout_s"]
    _, info = env.reset(seed=3)
    done = False
    while not done:
        _, _, terminated, truncated, info = env.step(np.asarray(info["baseline_action"], dtype=np.float32))
        done = terminated or truncated
    assert "dig timed out" in info["failure"], info["failure"]
    env.close()
    for make in (LoaderGymEnv, lambda *a, **kw: loader_gym.LoaderGymVectorEnv(2, *a, **kw)):
        with pytest.raises(LoaderGymError, match='config.overrides.pressure_solve = "secant": allowed bracketed, newton'):
            make("r520s", address=address, pressure_solve="secant")
        with pytest.raises(LoaderGymError, match=r"config.overrides.physics_step_s = 0.05: allowed 0 \(the machine's default, 0.002 s\) or \[0.0005, 0.005\]"):
            make("r520s", address=address, physics_step_s=0.05)
        with pytest.raises(LoaderGymError, match=r"config.overrides.free_air_steps = 4: allowed \[0, 2\]"):
            make("r520s", address=address, free_air_steps=4)
        with pytest.raises(LoaderGymError, match=r"config.overrides.alc_dig_timeout_s = 0.5: allowed \[1, 600\]"):
            make("r520s", address=address, alc_dig_timeout_s=0.5)
        with pytest.raises(LoaderGymError, match=r"config.revision = 99: allowed 0 \(the latest"):
            make("st14", address=address, revision=99)
    # Evaluate runs a policy preset: the env's knobs are refused before any call.
    with pytest.raises(TypeError, match="unexpected keyword argument 'alc_pose_timeout_s'; the plant's overrides are"):
        loader_gym.evaluate(episodes=1, alc_pose_timeout_s=20.0)


def test_a_server_without_the_revision_refuses_it_before_creating_envs(address, monkeypatch):
    import loader_gym.env
    import loader_gym.vector

    class OlderServer(loader_gym.Connection):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self.info.latest_revision = loader_gym.REVISION - 1

    monkeypatch.setattr(loader_gym.env, "Connection", OlderServer)
    monkeypatch.setattr(loader_gym.vector, "Connection", OlderServer)
    with pytest.raises(loader_gym.ProtocolMismatch, match=f"revision = {loader_gym.REVISION}: this server's latest revision is {loader_gym.REVISION - 1}"):
        gym.make(f"LoaderGym/R520S-Dig-v{loader_gym.REVISION}", address=address)
    with pytest.raises(loader_gym.ProtocolMismatch):
        loader_gym.LoaderGymVectorEnv(2, "r520s", address=address, revision=loader_gym.REVISION)
    LoaderGymEnv("r520s", address=address).close()  # 0, the server's latest, it has
    with pytest.raises(loader_gym.ProtocolMismatch):
        loader_gym.evaluate(episodes=1, revision=loader_gym.REVISION, connection=OlderServer(address))


def test_revision_6_is_5_but_for_the_r520s_4_ms_step_on_the_reduced_pile(address):
    for machine in ("ST14", "R520S"):
        assert_same_spaces(f"LoaderGym/{machine}-Dig-v5", f"LoaderGym/{machine}-Dig-v6", address)
    obs5, end5 = follow_the_alc("LoaderGym/ST14-Dig-v5", 5, address)
    obs6, end6 = follow_the_alc("LoaderGym/ST14-Dig-v6", 5, address)
    np.testing.assert_array_equal(obs5, obs6)
    # The R520S: another dig (the step reaches the plant), about as long, weighing
    # about the same load.
    obs5, end5 = follow_the_alc("LoaderGym/R520S-Dig-v5", 5, address)
    obs6, end6 = follow_the_alc("LoaderGym/R520S-Dig-v6", 5, address)
    assert end5["failure"] == end6["failure"] == "", (end5, end6)
    assert obs5.shape != obs6.shape or not np.array_equal(obs5, obs6)
    assert abs(end6["payload_weighed_kg"] / end5["payload_weighed_kg"] - 1) < 0.05, (end5, end6)
    assert abs(end6["dig_time_s"] / end5["dig_time_s"] - 1) < 0.1, (end5, end6)
