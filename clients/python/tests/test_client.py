"""The client as the ecosystem's tools use it: keyword arguments checked before any
server starts, rgb_array rendering, make_vec in every mode, the SB3 adapter's
methods, no ResourceWarning, the packaged binary found from anywhere, pickling, and
the v2 ids' scaled observations."""

import gc
import os
import pickle
import subprocess
import sys
import time
import uuid
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import loader_gym
from lifetime import tagged_env, wait_gone
from loader_gym import LoaderGymEnv, LoaderGymVectorEnv, SB3VecEnv
from loader_gym import connection as connection_module


@pytest.fixture
def no_server_may_start(monkeypatch):
    started = []
    real = connection_module.EmbeddedServer.__init__

    def spy(self, *a, **k):
        started.append(1)
        real(self, *a, **k)

    monkeypatch.setattr(connection_module.EmbeddedServer, "__init__", spy)
    return started


def test_render_mode_is_accepted_and_unknown_keywords_raise_type_error_before_any_server(no_server_may_start):
    with pytest.raises(TypeError, match="'colour'"):
        gym.make("LoaderGym/ST14-Dig-v2", colour="yellow")
    with pytest.raises(TypeError, match="'speed'"):
        gym.make_vec("LoaderGym/ST14-Dig-v2", 2, vectorization_mode="vector_entry_point", speed=2)
    with pytest.raises(TypeError, match="'colour'"):
        SB3VecEnv(2, colour="yellow")
    with pytest.raises(ValueError, match="render_mode = 'human'"):
        LoaderGymEnv(render_mode="human")
    with pytest.raises(TypeError):
        LoaderGymEnv(control_period_s="fast")  # the wrong type for an EnvConfig field
    assert not no_server_may_start, "a server was started for a config that could never work"
    env = gym.make("LoaderGym/ST14-Dig-v2", render_mode="rgb_array")
    assert env.render_mode == "rgb_array" and len(no_server_may_start) == 1
    env.close()


def test_sb3_make_vec_env_passes_render_mode_and_gets_an_env(address):
    # What stable-baselines3's make_vec_env does: gym.make(id, render_mode=...) and
    # only TypeError is caught for envs that take no render_mode.
    env = gym.make("LoaderGym/ST14-Dig-v2", render_mode="rgb_array", address=address)
    env.reset(seed=1)
    env.close()


def test_a_rendered_frame_has_the_right_shape_and_changes_as_the_bucket_curls(address):
    env = gym.make("LoaderGym/ST14-Dig-v2", render_mode="rgb_array", address=address)
    obs, info = env.reset(seed=3)
    first = env.render()
    assert first.shape == (240, 480, 3) and first.dtype == np.uint8
    assert env.metadata["render_fps"] == 20, "one frame per 0.05 s control step"
    for _ in range(40):
        obs, *_ = env.step(np.array([1.0], dtype=np.float32))  # curl
    later = env.render()
    changed = np.any(first != later, axis=2).sum()
    assert changed > 200, f"only {changed} pixels changed while the bucket curled"
    env.close()
    small = LoaderGymEnv("r520s", render_mode="rgb_array", render_size=(64, 32), address=address)
    small.reset(seed=1)
    assert small.render().shape == (32, 64, 3)
    small.close()
    none = LoaderGymEnv("st14", address=address)
    none.reset(seed=1)
    with pytest.warns(UserWarning, match="render_mode"):
        assert none.render() is None
    none.close()


def test_check_env_with_the_render_check(address):
    env = gym.make("LoaderGym/ST14-Dig-v2", render_mode="rgb_array", address=address)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert not [x for x in w if issubclass(x.category, UserWarning)], [str(x.message) for x in w]
    env.close()


@pytest.mark.parametrize("mode", ["sync", "async", "vector_entry_point"])
def test_make_vec_works_in_every_mode(mode):
    tag = uuid.uuid4().hex
    os.environ["LOADER_GYM_TEST_TAG"] = tag
    try:
        envs = gym.make_vec("LoaderGym/R520S-Dig-v2", 3, vectorization_mode=mode)
        obs, info = envs.reset(seed=4)
        assert obs.shape == (3, 14) and obs.dtype == np.float32
        for _ in range(5):
            obs, rew, term, trunc, info = envs.step(np.zeros((3, 1), dtype=np.float32))
        assert obs.shape == (3, 14) and rew.shape == (3,)
        if mode == "vector_entry_point":
            assert isinstance(envs, LoaderGymVectorEnv), "one server handle for all envs"
        envs.close()
    finally:
        del os.environ["LOADER_GYM_TEST_TAG"]
    assert not wait_gone(tag), "every server of the vector env stopped on close"


def test_the_vector_env_renders_each_env(address):
    envs = LoaderGymVectorEnv(2, "st14", address=address, render_mode="rgb_array")
    envs.reset(seed=1)
    frames = envs.render()
    assert len(frames) == 2 and all(f.shape == (240, 480, 3) for f in frames)
    envs.close()


def test_the_sb3_adapters_methods(address):
    venv = SB3VecEnv(3, "st14", address=address, seed=2, render_mode="rgb_array")
    venv.reset()
    assert venv.render_mode == "rgb_array"
    images = venv.get_images()
    assert len(images) == 3 and images[0].shape == (240, 480, 3)
    assert [f.shape for f in venv.env_method("render", indices=[1])] == [(240, 480, 3)]
    assert venv.get_attr("render_mode") == ["rgb_array"] * 3
    venv.set_attr("difficulty", 7, indices=[2])
    assert venv.get_attr("difficulty", indices=2) == [7]
    with pytest.raises(AttributeError):
        venv.get_attr("difficulty", indices=0)
    assert venv.env_method("get_wrapper_attr", "render_mode") == ["rgb_array"] * 3
    with pytest.raises(AttributeError, match="'fly'"):
        venv.env_method("fly")
    assert venv.env_is_wrapped(gym.wrappers.RecordEpisodeStatistics) == [True] * 3
    assert venv.env_is_wrapped(gym.wrappers.TimeLimit) == [False] * 3
    try:
        from stable_baselines3.common.monitor import Monitor
    except ImportError:
        pass
    else:
        assert venv.env_is_wrapped(Monitor) == [True] * 3
    venv.close()


def test_close_leaves_no_resource_warning():
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always", ResourceWarning)
        env = LoaderGymEnv("st14")
        env.reset(seed=1)
        env.close()
        del env
        gc.collect()
    assert not [x for x in w if issubclass(x.category, ResourceWarning)], [str(x.message) for x in w]


def test_a_dropped_env_stops_its_server():
    env = LoaderGymEnv("st14")
    pid = env._conn.process.pid
    del env
    gc.collect()
    deadline = time.monotonic() + 10
    while os.path.exists(f"/proc/{pid}") and time.monotonic() < deadline:
        try:
            os.waitpid(pid, os.WNOHANG)
        except ChildProcessError:
            pass
        time.sleep(0.05)
    assert not os.path.exists(f"/proc/{pid}"), "the server of a garbage-collected env is stopped"


def test_the_installed_package_finds_its_own_binary_from_any_directory(tmp_path):
    # No LOADER_GYM_BIN, no cargo target directory above the working directory.
    env = {k: v for k, v in tagged_env(uuid.uuid4().hex).items() if k != "LOADER_GYM_BIN"}
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + "/usr/bin:/bin"
    code = "import gymnasium as gym, loader_gym; e = gym.make('LoaderGym/ST14-Dig-v2'); e.reset(seed=1); print(e.unwrapped._conn._server.process.args[0]); e.close()"
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == str(connection_module.packaged_binary()), out.stdout


def test_a_connection_pickles_as_its_address(address):
    conn = loader_gym.Connection(address)
    copy = pickle.loads(pickle.dumps(conn))
    assert copy.address == conn.address and copy.process is None
    assert copy.info.protocol_version == 3
    copy.close()
    conn.close()


def test_v2_ids_observe_scaled_values_and_v1_raw(address):
    with pytest.warns(DeprecationWarning, match="v6"):
        v2 = gym.make("LoaderGym/ST14-Dig-v2", address=address)
    with pytest.warns(DeprecationWarning, match="v6"):
        v1 = gym.make("LoaderGym/ST14-Dig-v1", address=address)
    assert (v2.observation_space.low == -1).all() and (v2.observation_space.high == 1).all()
    raw = v1.observation_space
    a, _ = v1.reset(seed=9)
    b, _ = v2.reset(seed=9)
    np.testing.assert_allclose(b, 2 * (a - raw.low) / (raw.high - raw.low) - 1, atol=1e-5)
    assert np.abs(a).max() > 1e6 and np.abs(b).max() <= 1.0
    # The same dig in both: v2 pays the payload as it is captured, v1 at the end;
    # the returns are equal.
    returns, early = [0.0, 0.0], 0.0
    for t in range(2000):
        a, r1, term, trunc, info1 = v1.step(np.array([0.6], dtype=np.float32))
        b, r2, term2, trunc2, info2 = v2.step(np.array([0.6], dtype=np.float32))
        returns[0] += r1
        returns[1] += r2
        early += (r2 - r1) if t < 100 else 0.0
        if term or trunc:
            break
    assert (term, trunc) == (term2, trunc2) and info1["phase"] == info2["phase"] == "done"
    assert returns[0] == pytest.approx(returns[1], abs=1e-3) and returns[0] > 10
    assert early > 1.0, "v2 pays for captured material during the dig"
    v1.close()
    v2.close()


def test_pip_install_puts_the_command_on_the_path_and_python_m_runs_it(tmp_path):
    # The console script beside this venv's python, and `python -m loader_gym`, both
    # run the packaged binary with their arguments and its exit code.
    env = {k: v for k, v in tagged_env(uuid.uuid4().hex).items() if k != "LOADER_GYM_BIN"}
    env["PATH"] = os.path.dirname(sys.executable) + os.pathsep + "/usr/bin:/bin"
    script = os.path.join(os.path.dirname(sys.executable), "loader-gym")
    assert os.path.isfile(script), "pip installs a loader-gym command into the venv"
    for cmd in ([script], [sys.executable, "-m", "loader_gym"]):
        out = subprocess.run([*cmd, "--help"], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60)
        assert out.returncode == 0, out.stderr
        assert "reproduce" in out.stdout and "serve" in out.stdout, out.stdout
        out = subprocess.run([*cmd, "revisions"], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60)
        assert out.returncode == 0 and "R520S" in out.stdout, out.stderr
        out = subprocess.run([*cmd, "run", "--episodes", "0"], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60)
        assert out.returncode != 0 and "episodes" in out.stderr, (out.returncode, out.stderr)


def test_the_command_pointed_at_itself_says_so_instead_of_looping(tmp_path):
    script = os.path.join(os.path.dirname(sys.executable), "loader-gym")
    env = dict(tagged_env(uuid.uuid4().hex), LOADER_GYM_BIN=script)
    out = subprocess.run([script, "--help"], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=30)
    assert out.returncode == 2 and "is a script" in out.stderr, (out.returncode, out.stderr)
