"""Tuning over Evaluate."""

import numpy as np
import optuna
import pytest

import loader_gym
from loader_gym import LoaderGymError, evaluate, score


def test_evaluate_returns_dig_efficiency_arrays(server):
    r = evaluate({"target": 11e6}, episodes=6, connection=server)
    assert r["seed"].tolist() == [1, 2, 3, 4, 5, 6]
    assert r["success"].all() and (r["payload_weighed_kg"] > 10_000).all()
    again = evaluate({"target": 11e6}, episodes=6, connection=server)
    np.testing.assert_array_equal(r["dig_time_s"], again["dig_time_s"])
    # The simulator's physical work over td and the wheel slip, beside the sensed.
    assert (r["dig_work_true_j"] > 1e4).all() and ((0.0 <= r["wheel_slip_fraction"]) & (r["wheel_slip_fraction"] <= 1.0)).all()


def test_a_short_optuna_study_improves_on_its_first_trial(server):
    def objective(trial):
        target = trial.suggest_float("target", 8.5e6, 11.5e6)
        r = evaluate({"target": target}, episodes=6, connection=server)
        # Tonnes per second of digging, failures counting as zero.
        rate = np.where(r["success"], r["payload_weighed_kg"] / 1000.0 / np.nan_to_num(r["dig_time_s"], nan=1.0), 0.0)
        return float(rate.mean())

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="maximize", sampler=optuna.samplers.TPESampler(seed=0))
    study.optimize(objective, n_trials=10)
    assert study.best_value > study.trials[0].value, (study.trials[0].value, study.best_value)


def test_evaluate_reports_the_time_in_the_dig_and_the_protocols_score(server):
    r = evaluate({"target": 11e6}, episodes=4, connection=server)
    ok = r["success"]
    # A successful dig's time in the dig is its td (entry to breakout).
    np.testing.assert_allclose(r["digging_s"][ok], r["dig_time_s"][ok])
    assert (r["digging_s"] > 1.0).all()
    # Protocol v2: productivity over the ST14's 120 s cycle per attempt, a failure
    # charged its 20 s re-approach besides.
    assert r["machine"] == "st14" and loader_gym.protocol()["cycles"]["st14"] == {"overhead_s": 120.0, "reapproach_s": 20.0}
    time = r["digging_s"].sum() + 120.0 * len(ok) + 20.0 * (~ok).sum()
    expected = r["payload_weighed_kg"][ok].sum() / 1000.0 / time * 3600.0
    assert score(r) == pytest.approx(expected, rel=1e-12) and 100.0 < expected < 600.0
    # A site's own cycle, and protocol v1 (payload per second of dig) by name.
    assert score(r, cycle_s=60.0) > score(r)
    v1 = r["payload_weighed_kg"][ok].sum() / 1000.0 / r["digging_s"].sum()
    assert score(r, protocol=1) == v1 and 0.5 < v1 < 5.0
    with pytest.raises(ValueError, match="protocol = 3: allowed 1, 2"):
        score(r, protocol=3)
    with pytest.raises(ValueError, match="cycle_s = -1.0: allowed 0 to 3600 s"):
        score(r, cycle_s=-1.0)
    # A failed dig counts its time and no payload.
    failed = dict(r, success=np.array([False, *ok[1:]]))
    assert score(failed) < score(r)


def test_evaluate_takes_a_revision_and_plant_overrides_checked_by_the_server(server):
    kw = dict(machine="r520s", pile="queens_limestone", policy="case2", episodes=4, connection=server)
    latest = evaluate(**kw)
    first = evaluate(revision=1, **kw)
    bracketed = evaluate(pressure_solve="bracketed", **kw)
    assert latest["success"].any() and first["success"].any()
    # Revision 1's plant (2 ms, every step) digs otherwise, loads of the same size.
    assert not np.array_equal(first["dig_time_s"], latest["dig_time_s"])
    assert abs(np.nanmean(first["payload_weighed_kg"]) / np.nanmean(latest["payload_weighed_kg"]) - 1) < 0.1
    # The bracketed search over the latest: the same digs to the solver's tolerance.
    np.testing.assert_array_equal(bracketed["success"], latest["success"])
    ok = latest["success"]
    np.testing.assert_allclose(bracketed["payload_weighed_kg"][ok], latest["payload_weighed_kg"][ok], rtol=1e-5)
    with pytest.raises(LoaderGymError, match=r'overrides.pressure_solve = "secant": allowed bracketed, newton'):
        evaluate(episodes=1, pressure_solve="secant", connection=server)
    with pytest.raises(LoaderGymError, match=r"overrides.free_air_steps = 4: allowed \[0, 2\]"):
        evaluate(free_air_steps=4, **kw)
    with pytest.raises(LoaderGymError, match=r"overrides.physics_step_s = 0.02: allowed 0"):
        evaluate(physics_step_s=0.02, **kw)
    with pytest.raises(LoaderGymError, match=r"revision = 99: allowed 0 \(the latest"):
        evaluate(revision=99, **kw)
    with pytest.raises((TypeError, ValueError)):
        evaluate(episodes=1, free_air_steps=-1, connection=server)
    with pytest.raises(TypeError, match="unexpected keyword argument 'observation_scaling'"):
        evaluate(episodes=1, observation_scaling="raw", connection=server)
    with pytest.raises(ValueError, match="revision = -1"):
        evaluate(episodes=1, revision=-1, connection=server)
