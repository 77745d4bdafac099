//! `EnvConfig.pressure_solve` and `EvaluateRequest.pressure_solve` end to end, on the
//! real server: checked by name, unset is "bracketed" bit for bit, "newton" (what the
//! -v5 ids ask for) is wired to the plant: the ALC's dig of the same seed differs in
//! bits and weighs the same load to the solver's tolerance, and Evaluate gives what
//! the harness gives.

mod common;

use common::{assert_invalid, baseline_dig, client, evaluate_all, r520s_case2_evaluation, r520s_case2_harness, st14, start};
use loader_gym_server::Limits;
use loader_gym_server::pb::{self, AutoresetMode, EnvConfig};

#[tokio::test]
async fn the_pressure_solve_is_checked_unset_is_bracketed_and_newton_reaches_the_plant() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    for bad in ["secant", "Newton", " newton"] {
        let config = EnvConfig { pressure_solve: bad.into(), ..st14(AutoresetMode::NextStep) };
        let e = c.get_spec(config).await.unwrap_err();
        assert_invalid(&e, &format!("config.pressure_solve = {bad:?}: allowed bracketed, newton (\"\" for bracketed)"));
    }
    for machine in ["r520s", "st14"] {
        let config = |solve: &str| EnvConfig { machine: machine.into(), pressure_solve: solve.into(), ..st14(AutoresetMode::Disabled) };
        let unset = baseline_dig(&mut c, config(""), 7).await;
        let bracketed = baseline_dig(&mut c, config("bracketed"), 7).await;
        let newton = baseline_dig(&mut c, config("newton"), 7).await;
        assert_eq!(unset, bracketed, "{machine}: unset is not the bracketed search");
        assert!(unset.1.is_empty() && newton.1.is_empty(), "{machine}: the dig failed: {:?} {:?}", unset.1, newton.1);
        assert!(unset.2 > 100.0, "{machine}: weighed {} kg", unset.2);
        assert!((newton.2 - unset.2).abs() < 1e-6 * unset.2, "{machine}: weighed {} kg and {} kg", unset.2, newton.2);
        if machine == "r520s" {
            // The ST14's pump seldom saturates under the ALC, so its dig may not search.
            assert_ne!(unset.0, newton.0, "{machine}: Newton's search changed no bit");
        }
    }
}

#[tokio::test]
async fn evaluate_takes_the_pressure_solve_and_gives_what_the_harness_gives() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let req = |solve: &str| pb::EvaluateRequest { pressure_solve: solve.into(), ..r520s_case2_evaluation() };
    let e = c.evaluate(req("bisect")).await.unwrap_err();
    assert_invalid(&e, "pressure_solve = \"bisect\": allowed bracketed, newton (\"\" for bracketed)");
    let got = evaluate_all(&mut c, req("newton")).await.unwrap();
    let bracketed = r520s_case2_harness(|_| {});
    let want = r520s_case2_harness(|p| p.pressure_solve = loader_gym_plant::PressureSolve::Newton);
    // The weighed loads differ in bits (so the field reaches the plant), not beyond the tolerance.
    let loads = |eps: &[loader_gym_episode::Episode]| eps.iter().map(|e| e.metrics.payload_weighed_kg).collect::<Vec<_>>();
    assert_ne!(loads(&want), loads(&bracketed));
    for (n, b) in loads(&want).into_iter().zip(loads(&bracketed)) {
        match (n, b) {
            (Some(n), Some(b)) => assert!((n - b).abs() < 1e-6 * b, "weighed {b} kg and {n} kg"),
            (n, b) => assert_eq!(n, b, "one search weighed a load, the other not"),
        }
    }
    assert!(loads(&want).iter().flatten().count() >= 2, "the digs weigh loads: {:?}", loads(&want));
    assert_eq!(got.len(), 4);
    for (g, w) in got.iter().zip(&want) {
        assert_eq!((g.seed, g.dig_time_s, g.payload_weighed_kg), (w.metrics.seed, w.metrics.dig_time_s, w.metrics.payload_weighed_kg));
    }
}
