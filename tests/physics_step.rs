//! `EnvConfig.physics_step_s` and `EvaluateRequest.physics_step_s` end to end, on the
//! real server: checked against its range (and the free-air steps and the control
//! period against it), unset is the machine's own step bit for bit, and a set step
//! (the R520S's 4 ms, what its -v6 ids ask for) reaches the plant: the ALC's dig of
//! the same seed differs in bits and weighs about the same load, and Evaluate gives
//! what the harness gives on that step.

mod common;

use common::{assert_invalid, baseline_dig, client, evaluate_all, r520s_case2_evaluation, r520s_case2_harness, st14, start};
use loader_gym_server::Limits;
use loader_gym_server::pb::{self, AutoresetMode, EnvConfig};

fn r520s(physics_step_s: f64) -> EnvConfig {
    EnvConfig { machine: "r520s".into(), physics_step_s, ..st14(AutoresetMode::Disabled) }
}

#[tokio::test]
async fn the_physics_step_is_checked_unset_is_the_machines_own_and_a_set_one_reaches_the_plant() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    for bad in [-0.002, 0.0004, 0.0051, 0.01, f64::NAN, f64::INFINITY] {
        let e = c.get_spec(r520s(bad)).await.unwrap_err();
        assert_invalid(&e, &format!("config.physics_step_s = {bad}: allowed 0 (the machine's default, 0.002 s) or [0.0005, 0.005]"));
    }
    // The piles with bodies keep the machine's own step.
    for pile_model in ["rocks", "multiscale"] {
        let e = c.get_spec(EnvConfig { pile_model: pile_model.into(), ..r520s(0.004) }).await.unwrap_err();
        assert_invalid(
            &e,
            &format!(
                "config.physics_step_s = 0.004: allowed 0 (the machine's default, 0.002 s) with pile_model {pile_model}; another step only with the reduced pile"
            ),
        );
        c.get_spec(EnvConfig { pile_model: pile_model.into(), ..r520s(0.0) }).await.unwrap();
    }
    // The free-air steps stay within the 107 Hz pressure sensors' period (9.3 ms).
    let e = c.get_spec(EnvConfig { free_air_steps: 4, ..r520s(0.004) }).await.unwrap_err();
    assert_eq!(e.message(), "config.free_air_steps = 4: allowed [0, 2] (0 for 1)");
    c.get_spec(EnvConfig { free_air_steps: 2, ..r520s(0.004) }).await.unwrap();
    // A control period shorter than the physics step is refused, naming the step.
    let e = c.get_spec(EnvConfig { control_period_s: 0.003, ..r520s(0.004) }).await.unwrap_err();
    assert_eq!(e.message(), "config.control_period_s = 0.003: allowed [0.004, 1]");

    // Unset is each machine's default step, bit for bit.
    let st14 = |physics_step_s: f64| EnvConfig { physics_step_s, ..st14(AutoresetMode::Disabled) };
    assert_eq!(baseline_dig(&mut c, st14(0.0), 7).await, baseline_dig(&mut c, st14(0.005), 7).await, "st14: unset is not 5 ms");
    let unset = baseline_dig(&mut c, r520s(0.0), 7).await;
    assert_eq!(unset, baseline_dig(&mut c, r520s(0.002), 7).await, "r520s: unset is not 2 ms");
    // 4 ms reaches the plant: other bits, the same kind of dig.
    let coarse = baseline_dig(&mut c, r520s(0.004), 7).await;
    assert_ne!(unset.0, coarse.0, "r520s: a 4 ms step changed no bit");
    assert_eq!(coarse, baseline_dig(&mut c, r520s(0.004), 7).await, "r520s at 4 ms: the same seed gave another dig");
    assert!(unset.1.is_empty() && coarse.1.is_empty(), "the dig failed: {:?} {:?}", unset.1, coarse.1);
    assert!(unset.2 > 100.0 && (coarse.2 - unset.2).abs() < 0.05 * unset.2, "weighed {} kg at 2 ms and {} kg at 4 ms", unset.2, coarse.2);
}

#[tokio::test]
async fn evaluate_takes_the_physics_step_and_gives_what_the_harness_gives() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let req = |physics_step_s: f64| pb::EvaluateRequest { physics_step_s, ..r520s_case2_evaluation() };
    let e = c.evaluate(req(0.02)).await.unwrap_err();
    assert_invalid(&e, "physics_step_s = 0.02: allowed 0 (the machine's default, 0.002 s) or [0.0005, 0.005]");
    let got = evaluate_all(&mut c, req(0.004)).await.unwrap();
    let want = r520s_case2_harness(|p| p.dt_s = 0.004);
    let default = r520s_case2_harness(|_| {});
    let times = |eps: &[loader_gym_episode::Episode]| eps.iter().map(|e| e.metrics.dig_time_s).collect::<Vec<_>>();
    assert_ne!(times(&want), times(&default), "the 4 ms step changed no dig");
    assert_eq!(got.len(), 4);
    for (g, w) in got.iter().zip(&want) {
        assert_eq!((g.seed, g.dig_time_s, g.payload_weighed_kg), (w.metrics.seed, w.metrics.dig_time_s, w.metrics.payload_weighed_kg));
    }
}
