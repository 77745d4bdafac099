"""Tunes the ST14 ALC's target force and admittance gain with optuna over Evaluate:
maximise the evaluation protocol's score, productivity over the LHD's cycle [t/h]
(failed digs load nothing and cost their time), 20 seeds per trial.
`python clients/python/examples/tune_optuna.py [TRIALS]`."""

import sys

import optuna

from loader_gym import Connection, evaluate, score


def main():
    trials = int(sys.argv[1]) if len(sys.argv) > 1 else 30
    conn = Connection()

    def objective(trial):
        params = {"target": trial.suggest_float("target", 8.5e6, 12e6), "kp": trial.suggest_float("kp", 0.5e-9, 2.5e-9)}
        r = evaluate(params, episodes=20, connection=conn)
        ok = r["payload_weighed_kg"][r["success"]]
        trial.set_user_attr("payload_t", float(ok.mean() / 1000.0) if ok.size else 0.0)
        trial.set_user_attr("success", float(r["success"].mean()))
        return score(r)

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="maximize", sampler=optuna.samplers.TPESampler(seed=0))
    study.optimize(objective, n_trials=trials)
    first, best = study.trials[0], study.best_trial
    print(f"first trial: {first.value:.1f} t/h at {first.params}")
    print(f"best of {trials}: {best.value:.1f} t/h at target {best.params['target'] / 1e6:.2f} MN, kA {best.params['kp'] * 1e6:.5f} (m/s)/MN, payload {best.user_attrs['payload_t']:.2f} t, success {best.user_attrs['success']:.0%}")
    conn.close()


if __name__ == "__main__":
    main()
