"""No embedded server outlives its Python parent, however the parent ends: each case
runs a child interpreter that starts servers and ends in that way, then looks for
any server left (by a tag in the servers' environment, and by PID)."""

import signal
import subprocess
import sys
import textwrap
import uuid

import pytest

from lifetime import tagged_env, tagged_servers, wait_gone

PRELUDE = """
import os, sys, time
import gymnasium as gym
import loader_gym
def report(*pids):
    print(" ".join(str(p) for p in pids), flush=True)
"""


def run_child(body: str, tag: str, timeout_s: float = 120.0, kill_after_line: bool = False):
    """Runs `body` in a child interpreter with the tag set; returns (exit code, first line)."""
    code = PRELUDE + textwrap.dedent(body)
    child = subprocess.Popen([sys.executable, "-c", code], env=tagged_env(tag), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = child.stdout.readline().strip()
    if kill_after_line:
        assert line, child.stderr.read()
        assert tagged_servers(tag), "the child's servers are up before it is killed"
        child.send_signal(signal.SIGKILL)
    try:
        child.wait(timeout=timeout_s)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
        child.stdout.close()
        child.stderr.close()
    return child.returncode, line


CASES = {
    "normal exit without close": ("""
        env = gym.make("LoaderGym/ST14-Dig-v2")
        env.reset(seed=1)
        report(env.unwrapped._conn.process.pid)
    """, 0),
    "unhandled exception": ("""
        env = gym.make("LoaderGym/ST14-Dig-v2")
        report(env.unwrapped._conn.process.pid)
        raise RuntimeError("the user's bug")
    """, 1),
    "os._exit skipping every finalizer": ("""
        env = gym.make("LoaderGym/R520S-Dig-v2")
        report(env.unwrapped._conn.process.pid)
        os._exit(3)
    """, 3),
    "unclosed AsyncVectorEnv at exit": ("""
        envs = gym.make_vec("LoaderGym/ST14-Dig-v2", 2, vectorization_mode="async")
        envs.reset(seed=1)
        report(0)
    """, 0),
    "gymnasium benchmark_init": ("""
        from gymnasium.utils.performance import benchmark_init
        benchmark_init(lambda: gym.make("LoaderGym/ST14-Dig-v2"), target_duration=2)
        report(0)
    """, 0),
    "a crash during setup (a config the server refuses)": ("""
        try:
            gym.make("LoaderGym/ST14-Dig-v2", episode_time_limit_s=-5.0)
        except loader_gym.LoaderGymError as e:
            report(0)
            assert "episode_time_limit_s" in e.message
    """, 0),
}


@pytest.mark.parametrize("case", list(CASES))
def test_no_server_outlives_its_parent(case):
    body, want_code = CASES[case]
    tag = uuid.uuid4().hex
    code, line = run_child(body, tag)
    assert code == want_code, f"{case}: exit code {code}"
    assert line, f"{case}: the child reported nothing"
    # The tagged servers, and those the child reported by PID, are all gone.
    left = wait_gone(tag, [pid for pid in map(int, line.split()) if pid])
    assert not left, f"{case}: servers left behind: {left}"


def test_sigkill_of_the_parent_ends_its_servers():
    tag = uuid.uuid4().hex
    body = """
        envs = [gym.make("LoaderGym/ST14-Dig-v2") for _ in range(3)]
        report(*(e.unwrapped._conn.process.pid for e in envs))
        time.sleep(120)
    """
    code, line = run_child(body, tag, kill_after_line=True)
    assert code == -signal.SIGKILL
    assert len(line.split()) == 3
    left = wait_gone(tag, [int(pid) for pid in line.split()])
    assert not left, f"servers left behind after SIGKILL: {left}"


def test_a_forked_child_does_not_stop_its_parents_server():
    tag = uuid.uuid4().hex
    body = """
        import gc
        env = gym.make("LoaderGym/ST14-Dig-v2")
        pid = os.fork()
        if pid == 0:
            del env
            gc.collect()
            os._exit(0)
        os.waitpid(pid, 0)
        obs, info = env.reset(seed=1)
        env.step(info["baseline_action"])
        report(env.unwrapped._conn.process.pid)
        env.close()
    """
    code, line = run_child(body, tag)
    assert code == 0 and line, "the parent's env still works after its forked child dropped a copy"
    assert not wait_gone(tag)
