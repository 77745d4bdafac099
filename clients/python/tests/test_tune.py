"""Tuning over Evaluate."""

import numpy as np
import optuna
import pytest

from loader_gym import LoaderGymError, evaluate, score


def test_evaluate_returns_dig_efficiency_arrays(server):
    r = evaluate({"target": 11e6}, episodes=6, connection=server)
    assert r["seed"].tolist() == [1, 2, 3, 4, 5, 6]
    assert r["success"].all() and (r["payload_weighed_kg"] > 10_000).all()
    again = evaluate({"target": 11e6}, episodes=6, connection=server)
    np.testing.assert_array_equal(r["dig_time_s"], again["dig_time_s"])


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
    expected = r["payload_weighed_kg"][ok].sum() / 1000.0 / r["digging_s"].sum()
    assert score(r) == expected and 0.5 < expected < 5.0
    # A failed dig counts its time and no payload.
    failed = dict(r, success=np.array([False, *ok[1:]]))
    assert score(failed) < score(r)


def test_evaluate_takes_free_air_steps_checked_by_the_server(server):
    every = evaluate({"target": 11e6}, episodes=6, connection=server)
    spanning = evaluate({"target": 11e6}, episodes=6, free_air_steps=4, connection=server)
    assert spanning["success"].all() and (spanning["payload_weighed_kg"] > 10_000).all()
    # The same digs integrated differently off the pile: not the same bits, close on average.
    assert not np.array_equal(every["payload_weighed_kg"], spanning["payload_weighed_kg"])
    assert abs(spanning["payload_weighed_kg"].mean() / every["payload_weighed_kg"].mean() - 1) < 0.05
    with pytest.raises(LoaderGymError, match=r"free_air_steps = 5: allowed \[0, 4\]"):
        evaluate(episodes=1, free_air_steps=5, connection=server)
    with pytest.raises(ValueError, match="free_air_steps = -1"):
        evaluate(episodes=1, free_air_steps=-1, connection=server)


def test_evaluate_takes_the_pressure_solve_checked_by_the_server(server):
    kw = dict(machine="r520s", pile="queens_limestone", policy="case2", episodes=4, connection=server)
    bracketed = evaluate(**kw)
    newton = evaluate(pressure_solve="newton", **kw)
    assert bracketed["success"].any()
    np.testing.assert_array_equal(newton["success"], bracketed["success"])
    # The same digs to the solver's tolerance, not the same bits.
    ok = bracketed["success"]
    assert not np.array_equal(newton["payload_weighed_kg"][ok], bracketed["payload_weighed_kg"][ok])
    np.testing.assert_allclose(newton["payload_weighed_kg"][ok], bracketed["payload_weighed_kg"][ok], rtol=1e-6)
    with pytest.raises(LoaderGymError, match=r'pressure_solve = "secant": allowed bracketed, newton'):
        evaluate(episodes=1, pressure_solve="secant", connection=server)
    with pytest.raises(ValueError, match="pressure_solve = 1"):
        evaluate(episodes=1, pressure_solve=1, connection=server)


def test_evaluate_takes_the_physics_step_checked_by_the_server(server):
    kw = dict(machine="r520s", pile="queens_limestone", policy="case2", episodes=4, connection=server)
    default = evaluate(**kw)
    coarse = evaluate(physics_step_s=0.004, **kw)
    assert default["success"].any() and coarse["success"].any()
    # Other digs (the step reaches the plant), loads of the same size.
    assert not np.array_equal(coarse["dig_time_s"], default["dig_time_s"])
    assert abs(np.nanmean(coarse["payload_weighed_kg"]) / np.nanmean(default["payload_weighed_kg"]) - 1) < 0.05
    with pytest.raises(LoaderGymError, match=r"physics_step_s = 0.02: allowed 0 \(the machine's default, 0.002 s\) or \[0.0005, 0.005\]"):
        evaluate(episodes=1, physics_step_s=0.02, **{k: v for k, v in kw.items() if k != "episodes"})
    with pytest.raises(LoaderGymError, match=r"free_air_steps = 4: allowed \[0, 2\]"):
        evaluate(episodes=1, physics_step_s=0.004, free_air_steps=4, connection=server, machine="r520s", pile="queens_limestone", policy="case2")
    with pytest.raises(ValueError, match="physics_step_s = '4ms'"):
        evaluate(episodes=1, physics_step_s="4ms", connection=server)
