"""Tunes the R520S PI ALC's (Case 2) gains with CMA-ES (`pip install cma`) over
Evaluate: maximise mean weighed payload minus 50 kg per second of dig time.
`python clients/python/examples/tune_cma.py [GENERATIONS]`."""

import sys

import cma
import numpy as np

from loader_gym import Connection, evaluate


def main():
    generations = int(sys.argv[1]) if len(sys.argv) > 1 else 8
    conn = Connection()

    def cost(x):
        # Search in log10 of kp and of the target in kN.
        params = {"kp": 10 ** x[0], "target": 10 ** x[1] * 1e3}
        r = evaluate(params, machine="r520s", pile="queens_limestone", policy="case2", episodes=12, connection=conn)
        score = np.where(r["success"], np.nan_to_num(r["payload_weighed_kg"]) - 50.0 * np.nan_to_num(r["dig_time_s"]), 0.0)
        return -float(score.mean())

    x0 = [np.log10(1.0e-7), np.log10(178.0)]
    # Within the R520S's ranges (the server refuses others, naming them): kp 1e-9 to
    # 1e-5 (m/s)/N, fT 50 to 400 kN (at most twice its largest sensed boom force).
    bounds = [[np.log10(1e-9), np.log10(50.0)], [np.log10(1e-5), np.log10(400.0)]]
    es = cma.CMAEvolutionStrategy(x0, 0.3, {"seed": 1, "verbose": -9, "popsize": 6, "bounds": bounds})
    first = cost(x0)
    for g in range(generations):
        xs = es.ask()
        es.tell(xs, [cost(x) for x in xs])
    best = es.result.xbest
    print(f"paper gains (kp 1e-7, fT 178 kN): score {-first:.0f}")
    print(f"best after {generations} generations: kp {10 ** best[0]:.2e}, fT {10 ** best[1]:.0f} kN, score {-es.result.fbest:.0f}")
    conn.close()


if __name__ == "__main__":
    main()
