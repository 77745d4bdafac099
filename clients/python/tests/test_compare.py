"""loader_gym.compare under the evaluation protocol: the ALC against itself shows
no difference, saturated digging on the R520S is found lighter at 95 %, the same
seeds give the same report byte for byte, and an agent that raises or returns a bad
action is named with its dig and step."""

import pathlib

import numpy as np
import pytest

import loader_gym
from loader_gym import ComparisonError


def full_curl(obs):
    return np.array([1.0], dtype=np.float32)


def test_the_protocol_comes_from_the_binary():
    p = loader_gym.protocol()
    assert p["version"] == 2 and p["first_evaluation_seed"] == 1_000_000 and p["evaluation_digs"] == 100
    assert p["score"] == "productivity_t_per_h" and p["cycles"]["r520s"] == {"overhead_s": 30.0, "reapproach_s": 10.0}
    v1 = loader_gym.protocol(1)
    assert v1["version"] == 1 and "cycles" not in v1
    with pytest.raises(ValueError, match="version = 3: allowed 1, 2"):
        loader_gym.protocol(3)


def test_the_alc_against_itself_differs_in_nothing(address, tmp_path):
    s = loader_gym.compare(lambda obs, info: info["baseline_action"], "LoaderGym/R520S-Dig-v2", digs=15, out=tmp_path, label="ALC copy", address=address, progress=False)
    assert s["protocol"] == 2 and s["digs"][0]["seed"] == 1_000_000 and len(s["digs"]) == 30
    for key, m in s["metrics"].items():
        assert m["diff"]["lo"] is None or m["diff"]["lo"] <= 0 <= m["diff"]["hi"], (key, m)
        assert m["verdict"] == "no difference at 95 %", (key, m)


def test_saturated_digging_is_found_lighter_than_case2(address, tmp_path):
    s = loader_gym.compare(full_curl, "LoaderGym/R520S-Dig-v2", digs=20, out=tmp_path, label="full curl", address=address, progress=False)
    # Protocol v2: less productive over the R520S's 30 s cycle, the field's verdict.
    productivity = s["metrics"]["productivity"]
    assert productivity["diff"]["hi"] < 0 and productivity["verdict"] == "ALC better (higher)", productivity
    assert s["metrics"]["payload_weighed"]["verdict"] == "ALC better (higher)"
    assert s["metrics"]["dig_time"]["verdict"] == "full curl better (lower)"
    # The env reports the simulator's physical work and wheel slip at an episode's end.
    assert s["metrics"]["wheel_slip"]["a"]["value"] is not None
    assert 1.0 < s["metrics"]["work_per_tonne_true"]["b"]["value"] < 100.0, s["metrics"]["work_per_tonne_true"]
    report = pathlib.Path(s["report"]).read_text()
    assert "full curl against ALC" in report and "| productivity: payload over dig time + 30 s cycle per attempt (+ 10 s per failure) [t/h] | 20 |" in report
    # Protocol v1 by name: payload per second of dig ranks the full curl first.
    v1 = loader_gym.compare(full_curl, "LoaderGym/R520S-Dig-v2", digs=20, out=tmp_path / "v1", label="full curl", address=address, progress=False, protocol_version=1)
    assert v1["protocol"] == 1 and v1["metrics"]["score"]["verdict"] == "full curl better (higher)", v1["metrics"]["score"]
    assert "| Md weighed, failures as 0 [kg] | 20 |" in pathlib.Path(v1["report"]).read_text()
    for f in ("digs.csv", "traces.csv", "summary.json", "paired.png", "histograms.png", "traces.png"):
        assert (tmp_path / f).stat().st_size > 0, f


def test_the_same_seeds_give_the_same_report_byte_for_byte(address, tmp_path):
    agent = lambda obs: np.array([0.6], dtype=np.float32)  # noqa: E731
    for run in ("one", "two"):
        loader_gym.compare(agent, "LoaderGym/R520S-Dig-v2", digs=8, out=tmp_path / run, address=address, progress=False)
    names = sorted(p.name for p in (tmp_path / "one").iterdir())
    assert "report.md" in names and "paired.png" in names
    for n in names:
        assert (tmp_path / "one" / n).read_bytes() == (tmp_path / "two" / n).read_bytes(), n


class Broken:
    """An SB3-style agent that fails on its 5th call of the 2nd dig."""

    def __init__(self, fail):
        self.calls, self.fail = 0, fail

    def predict(self, obs, deterministic=True):
        self.calls += 1
        if self.calls == self.fail:
            raise ZeroDivisionError("the agent's own bug")
        return np.array([1.0], dtype=np.float32), None


def test_an_agent_that_raises_is_named_with_its_dig_and_step(address, tmp_path):
    first = loader_gym.compare(full_curl, "LoaderGym/R520S-Dig-v2", digs=1, out=tmp_path / "probe", address=address, progress=False)
    steps = len([1 for line in (tmp_path / "probe" / "traces.csv").read_text().splitlines() if line.startswith("a,")])
    with pytest.raises(ComparisonError) as e:
        loader_gym.compare(Broken(steps + 5), "LoaderGym/R520S-Dig-v2", digs=3, out=tmp_path / "x", address=address, progress=False)
    assert "dig 2 of 3 (seed 1000001), step 5: agent raised ZeroDivisionError: the agent's own bug" in str(e.value)
    # What was finished is on disk: the first seed's two digs.
    lines = (tmp_path / "x" / "digs.csv").read_text().splitlines()
    assert len(lines) == 3 and lines[1].startswith("a,agent,1000000,") and lines[2].startswith("b,ALC,1000000,")
    assert first["digs"][0]["seed"] == 1_000_000


@pytest.mark.parametrize(
    "action, words",
    [
        (np.array([np.nan], dtype=np.float32), "returned [nan]: allowed 1 finite floats"),
        (np.array([2.0], dtype=np.float32), "returned [2.0]: allowed 1 finite floats in [[-1.0], [1.0]]"),
        (np.zeros(3, dtype=np.float32), "returned array([0., 0., 0.]"),
        ("curl", "returned 'curl'"),
    ],
)
def test_an_agent_that_returns_a_bad_action_is_named(address, tmp_path, action, words):
    with pytest.raises(ComparisonError) as e:
        loader_gym.compare(lambda obs: action, "LoaderGym/R520S-Dig-v2", digs=2, out=tmp_path, address=address, progress=False)
    assert str(e.value).startswith("dig 1 of 2 (seed 1000000), step 1: agent returned"), str(e.value)
    assert words in str(e.value), str(e.value)
