"""The Gymnasium env against a real server."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import loader_gym
from loader_gym import LoaderGymEnv, LoaderGymError


def test_check_env_passes_without_warnings(address):
    # The raw config, and the R520S's v6 ids' settings (its 4 ms step).
    for machine, settings in (("st14", {}), ("r520s", loader_gym.V6)):
        env = LoaderGymEnv(machine, address=address, **settings)
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            check_env(env, skip_render_check=True)
        assert not [x for x in w if issubclass(x.category, UserWarning)], (machine, [str(x.message) for x in w])
        env.close()
        env.close()  # safe twice


def test_gymnasium_make_with_registered_ids(address):
    env = gym.make("LoaderGym/R520S-Dig-v2", address=address)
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
    assert "protocol 2" in str(e.value)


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
    env = gym.make("LoaderGym/ST14-Rocks-Dig-v2", address=address)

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
    with pytest.warns(DeprecationWarning, match="v5"), pytest.raises(gym.error.DeprecatedEnv):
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


def test_v4_is_v3_with_free_air_steps(address):
    assert gym.spec("LoaderGym/ST14-Dig-v4").kwargs == {**gym.spec("LoaderGym/ST14-Dig-v3").kwargs, "free_air_steps": 4}
    for machine in ("ST14", "R520S"):
        assert_same_spaces(f"LoaderGym/{machine}-Dig-v3", f"LoaderGym/{machine}-Dig-v4", address)
        # The ALC's dig from the same seed: the approach in free-air steps reaches the
        # pile a little differently, and the dig still weighs its load.
        obs3, end3 = follow_the_alc(f"LoaderGym/{machine}-Dig-v3", 5, address)
        obs4, end4 = follow_the_alc(f"LoaderGym/{machine}-Dig-v4", 5, address)
        assert not np.array_equal(obs3[0], obs4[0]), machine
        assert end3["failure"] == end4["failure"] == "", (end3, end4)
        assert end4["payload_weighed_kg"] > 0.5 * end3["payload_weighed_kg"] > 0, (end3, end4)


def test_v5_is_v4_with_newtons_pressure_search(address):
    assert gym.spec("LoaderGym/R520S-Dig-v5").kwargs == {**gym.spec("LoaderGym/R520S-Dig-v4").kwargs, "pressure_solve": "newton"}
    for machine in ("R520S", "ST14"):
        assert_same_spaces(f"LoaderGym/{machine}-Dig-v4", f"LoaderGym/{machine}-Dig-v5", address)
        # The ALC's dig from the same seed: the same dig to the solver's tolerance (the
        # float32 observations of this one equal), the R520S's (whose open centre
        # searches whenever a valve meters) not to the bit of its weighed load.
        obs4, end4 = follow_the_alc(f"LoaderGym/{machine}-Dig-v4", 5, address)
        obs5, end5 = follow_the_alc(f"LoaderGym/{machine}-Dig-v5", 5, address)
        assert obs4.shape == obs5.shape, machine
        np.testing.assert_allclose(obs5, obs4, rtol=1e-4, atol=1e-5, err_msg=machine)
        if machine == "R520S":
            assert end4["payload_weighed_kg"] != end5["payload_weighed_kg"], machine
        assert end4["failure"] == end5["failure"] == "", (end4, end5)
        assert abs(end5["payload_weighed_kg"] - end4["payload_weighed_kg"]) < 1e-4 * end4["payload_weighed_kg"], (end4, end5)


def server_without(feature, address, monkeypatch):
    """Checks the real server names `feature`, then makes the envs (and returns a
    connection class) see it as a server built before the feature would describe
    itself: the same server, its ServerInfo.features without that name."""
    import loader_gym.env
    import loader_gym.vector

    real = loader_gym.Connection(address)
    try:
        assert feature in real.info.features
    finally:
        real.close()

    class OlderServer(loader_gym.Connection):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            kept = [f for f in self.info.features if f != feature]
            del self.info.features[:]
            self.info.features.extend(kept)

    monkeypatch.setattr(loader_gym.env, "Connection", OlderServer)
    monkeypatch.setattr(loader_gym.vector, "Connection", OlderServer)
    return OlderServer


def test_a_server_without_the_pressure_solve_refuses_a_v5_config_instead_of_ignoring_it(address, monkeypatch):
    # A name the server refuses is named, by the single and the vector env alike.
    for make in (LoaderGymEnv, lambda *a, **kw: loader_gym.LoaderGymVectorEnv(2, *a, **kw)):
        with pytest.raises(LoaderGymError, match='config.pressure_solve = "secant": allowed bracketed, newton'):
            make("r520s", address=address, pressure_solve="secant")
    OlderServer = server_without("pressure_solve", address, monkeypatch)
    for make in (lambda **kw: LoaderGymEnv("r520s", address=address, **kw), lambda **kw: loader_gym.LoaderGymVectorEnv(2, "r520s", address=address, **kw)):
        with pytest.raises(loader_gym.ProtocolMismatch, match="pressure_solve = 'newton'.*lack pressure_solve"):
            make(pressure_solve="newton")
        make().close()  # nothing asked, nothing to refuse
    with pytest.raises(loader_gym.ProtocolMismatch, match="lack pressure_solve"):
        loader_gym.evaluate(episodes=1, pressure_solve="newton", connection=OlderServer(address))


def test_v6_is_v5_with_a_4_ms_step_for_the_r520s_alone(address):
    assert gym.spec("LoaderGym/R520S-Dig-v6").kwargs == {**gym.spec("LoaderGym/R520S-Dig-v5").kwargs, "physics_step_s": 0.004, "free_air_steps": 2}
    assert gym.spec("LoaderGym/R520S-Full-v6").kwargs["physics_step_s"] == 0.004
    # The ST14 (5 ms already) and the rock piles stay at v5.
    for unchanged in ("ST14-Dig", "ST14-Full", "R520S-Rocks-Dig", "ST14-Rocks-Full"):
        with pytest.raises(gym.error.VersionNotFound):
            gym.spec(f"LoaderGym/{unchanged}-v6")
    assert_same_spaces("LoaderGym/R520S-Dig-v5", "LoaderGym/R520S-Dig-v6", address)
    # The ALC's dig from the same seed: another dig (the step reaches the plant),
    # about as long, weighing about the same load.
    obs5, end5 = follow_the_alc("LoaderGym/R520S-Dig-v5", 5, address)
    obs6, end6 = follow_the_alc("LoaderGym/R520S-Dig-v6", 5, address)
    assert end5["failure"] == end6["failure"] == "", (end5, end6)
    assert obs5.shape != obs6.shape or not np.array_equal(obs5, obs6)
    assert abs(end6["payload_weighed_kg"] / end5["payload_weighed_kg"] - 1) < 0.05, (end5, end6)
    assert abs(end6["dig_time_s"] / end5["dig_time_s"] - 1) < 0.1, (end5, end6)


def test_a_server_without_the_physics_step_refuses_a_v6_config_instead_of_ignoring_it(address, monkeypatch):
    for make in (LoaderGymEnv, lambda *a, **kw: loader_gym.LoaderGymVectorEnv(2, *a, **kw)):
        with pytest.raises(LoaderGymError, match=r"config.physics_step_s = 0.05: allowed 0 \(the machine's default, 0.002 s\) or \[0.0005, 0.005\]"):
            make("r520s", address=address, physics_step_s=0.05)
        with pytest.raises(LoaderGymError, match=r"config.free_air_steps = 4: allowed \[0, 2\]"):
            make("r520s", address=address, physics_step_s=0.004, free_air_steps=4)
    OlderServer = server_without("physics_step", address, monkeypatch)
    with pytest.raises(loader_gym.ProtocolMismatch, match="physics_step_s = 0.004.*lack physics_step"):
        gym.make("LoaderGym/R520S-Dig-v6", address=address)
    with pytest.raises(loader_gym.ProtocolMismatch, match="lack physics_step"):
        loader_gym.LoaderGymVectorEnv(2, "r520s", address=address, **loader_gym.V6)
    gym.make("LoaderGym/R520S-Dig-v5", address=address).close()  # nothing asked, nothing to refuse
    with pytest.raises(loader_gym.ProtocolMismatch, match="lack physics_step"):
        loader_gym.evaluate(episodes=1, machine="r520s", pile="queens_limestone", policy="case2", physics_step_s=0.004, connection=OlderServer(address))
