"""Tuning over Evaluate."""

import numpy as np
import optuna

from loader_gym import evaluate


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
