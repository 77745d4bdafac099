//! `EnvConfig.free_air_steps` and `EvaluateRequest.free_air_steps` end to end, on the
//! real server: checked by name, unset is every step at the physics step bit for bit,
//! 4 (what the -v4 ids ask for) is wired to the plant: the ALC's dig of the same seed
//! changes and still weighs a load, and Evaluate gives what the harness gives.

mod common;

use common::{baseline_dig, client, evaluate_all, r520s_case2_evaluation, r520s_case2_harness, st14, start};
use loader_gym_server::Limits;
use loader_gym_server::pb::{self, AutoresetMode, EnvConfig};
use tonic::Code;

#[tokio::test]
async fn free_air_steps_are_checked_unset_is_every_step_and_four_reaches_the_plant() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    for (machine, bad) in [("st14", 5), ("r520s", 5), ("st14", u32::MAX)] {
        let config = EnvConfig { machine: machine.into(), free_air_steps: bad, ..st14(AutoresetMode::NextStep) };
        let e = c.get_spec(config).await.unwrap_err();
        assert!(
            e.code() == Code::InvalidArgument && e.message() == format!("config.free_air_steps = {bad}: allowed [0, 4] (0 for 1)"),
            "{}",
            e.message()
        );
    }
    for machine in ["st14", "r520s"] {
        let config = |k: u32| EnvConfig { machine: machine.into(), free_air_steps: k, ..st14(AutoresetMode::Disabled) };
        let unset = baseline_dig(&mut c, config(0), 7).await;
        let one = baseline_dig(&mut c, config(1), 7).await;
        let four = baseline_dig(&mut c, config(4), 7).await;
        assert_eq!(unset, one, "{machine}: unset is not every step at the physics step");
        assert!(unset.1.is_empty() && four.1.is_empty(), "{machine}: the dig failed: {:?} {:?}", unset.1, four.1);
        assert_ne!(unset.0, four.0, "{machine}: free-air steps changed nothing");
        // One dig is chaotic (a small change of the entry moves the dig's path): both
        // weigh a load; the ALC's metrics over many seeds are compared in
        // `episode/tests/free_air.rs`.
        assert!(unset.2 > 100.0 && four.2 > 100.0, "{machine}: weighed {} kg and {} kg", unset.2, four.2);
    }
}

#[tokio::test]
async fn evaluate_takes_free_air_steps_and_gives_what_the_harness_gives() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let req = |k: u32| pb::EvaluateRequest { free_air_steps: k, ..r520s_case2_evaluation() };
    let e = c.evaluate(req(5)).await.unwrap_err();
    assert!(e.code() == Code::InvalidArgument && e.message() == "free_air_steps = 5: allowed [0, 4] (0 for 1)", "{}", e.message());
    let got = evaluate_all(&mut c, req(4)).await.unwrap();
    let every_step = r520s_case2_harness(|_| {});
    let want = r520s_case2_harness(|p| p.free_air_steps = 4);
    let key = |m: &loader_gym_controllers::DigMetrics| (m.dig_time_s, m.payload_weighed_kg);
    assert_ne!(want.iter().map(|e| key(&e.metrics)).collect::<Vec<_>>(), every_step.iter().map(|e| key(&e.metrics)).collect::<Vec<_>>());
    assert_eq!(got.len(), 4);
    for (g, w) in got.iter().zip(&want) {
        assert_eq!((g.seed, g.dig_time_s, g.payload_weighed_kg), (w.metrics.seed, w.metrics.dig_time_s, w.metrics.payload_weighed_kg));
    }
}
