//! Revisions and their overrides end to end, on the real server: no revision is the
//! latest, for envs and for Evaluate; an old revision is reachable by number; each
//! override is checked by its field path (carried as a BadRequest detail) and
//! reaches the plant; an override equal to the revision's value changes no bit; the
//! spec says the revision and what was overridden.

mod common;

use common::{assert_invalid, baseline_dig, client, evaluate_all, r520s_case2_evaluation, r520s_case2_harness, st14, start};
use loader_gym_plant::PressureSolve;
use loader_gym_server::Limits;
use loader_gym_server::gym::LATEST_REVISION;
use loader_gym_server::pb::{self, AutoresetMode, EnvConfig, RevisionOverrides};
use tonic_types::StatusExt;

fn r520s(revision: u32, overrides: RevisionOverrides) -> EnvConfig {
    EnvConfig { machine: "r520s".into(), revision, overrides: Some(overrides), ..st14(AutoresetMode::Disabled) }
}

fn bad_request_field(e: &tonic::Status) -> String {
    e.get_details_bad_request().expect("a BadRequest detail").field_violations[0].field.clone()
}

#[tokio::test]
async fn revisions_and_overrides_are_checked_by_field_and_the_spec_says_what_an_env_follows() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let latest = c.get_spec(st14(AutoresetMode::Disabled)).await.unwrap().into_inner();
    assert_eq!((latest.revision, latest.overrides.len()), (LATEST_REVISION, 0));
    let info = c.get_server_info(pb::GetServerInfoRequest {}).await.unwrap().into_inner();
    assert_eq!(info.latest_revision, LATEST_REVISION);
    assert_eq!(info.revisions.iter().map(|r| r.number).collect::<Vec<_>>(), (1..=LATEST_REVISION).collect::<Vec<_>>());
    let e = c.get_spec(EnvConfig { revision: LATEST_REVISION + 1, ..st14(AutoresetMode::Disabled) }).await.unwrap_err();
    assert_invalid(
        &e,
        &format!("config.revision = {}: allowed 0 (the latest, {LATEST_REVISION}) or 1 to {LATEST_REVISION}", LATEST_REVISION + 1),
    );
    assert_eq!(bad_request_field(&e), "config.revision");

    let o = |f: fn(&mut RevisionOverrides)| {
        let mut o = RevisionOverrides::default();
        f(&mut o);
        o
    };
    for (overrides, field, message) in [
        (o(|o| o.pressure_solve = Some("secant".into())), "pressure_solve", "= \"secant\": allowed bracketed, newton"),
        (o(|o| o.observation_scaling = Some("minmax".into())), "observation_scaling", "= \"minmax\": allowed raw, scaled"),
        (o(|o| o.alc_pose_timeout_s = Some(0.5)), "alc_pose_timeout_s", "= 0.5: allowed [1, 600]"),
        (o(|o| o.alc_dig_timeout_s = Some(601.0)), "alc_dig_timeout_s", "= 601: allowed [1, 600]"),
        (o(|o| o.free_air_steps = Some(3)), "free_air_steps", "= 3: allowed [0, 2] (0 for 1)"),
        (o(|o| o.physics_step_s = Some(0.02)), "physics_step_s", "= 0.02: allowed 0 (the machine's default, 0.002 s) or [0.0005, 0.005]"),
    ] {
        let e = c.get_spec(r520s(0, overrides)).await.unwrap_err();
        assert_invalid(&e, &format!("config.overrides.{field} {message}"));
        assert_eq!(bad_request_field(&e), format!("config.overrides.{field}"));
    }
    // The piles with bodies keep the machine's own step.
    let rocks = EnvConfig { pile_model: "rocks".into(), ..r520s(5, o(|o| o.physics_step_s = Some(0.004))) };
    let e = c.get_spec(rocks).await.unwrap_err();
    assert!(e.message().ends_with("with pile_model rocks; another step only with the reduced pile"), "{}", e.message());
    // The control period is checked against the revision's step (4 ms at the latest).
    let e = c.get_spec(EnvConfig { control_period_s: 0.003, ..r520s(0, RevisionOverrides::default()) }).await.unwrap_err();
    assert_eq!(e.message(), "config.control_period_s = 0.003: allowed [0.004, 1]");

    let spec = c.get_spec(r520s(3, o(|o| o.pressure_solve = Some("newton".into())))).await.unwrap().into_inner();
    assert_eq!((spec.revision, spec.overrides), (3, vec!["pressure_solve".to_string()]));
    let raw = c.get_spec(r520s(1, RevisionOverrides::default())).await.unwrap().into_inner();
    assert!(raw.observations.iter().any(|o| o.high > 1.0), "revision 1's observations are raw");
    assert!(latest.observations.iter().all(|o| (o.low, o.high) == (-1.0, 1.0)), "the latest revision's are scaled");
}

#[tokio::test]
async fn an_override_reaches_the_plant_and_one_equal_to_the_revisions_value_changes_no_bit() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let none = RevisionOverrides::default;
    // Seed 3 digs and weighs a load at the latest revision and at the others below.
    let latest = baseline_dig(&mut c, r520s(0, none()), 3).await;
    assert_eq!(latest, baseline_dig(&mut c, r520s(LATEST_REVISION, none()), 3).await, "0 is not the latest revision");
    let same = RevisionOverrides { pressure_solve: Some("newton".into()), physics_step_s: Some(0.004), ..none() };
    assert_eq!(latest, baseline_dig(&mut c, r520s(0, same), 3).await, "overriding a knob with its own value changed the dig");
    let bracketed = baseline_dig(&mut c, r520s(0, RevisionOverrides { pressure_solve: Some("bracketed".into()), ..none() }), 3).await;
    // Both searches find the pressure to under 1 Pa: the float32 observations may
    // agree, the weighed payload (float64) does not to the bit.
    assert_ne!((&latest.0, latest.2.to_bits()), (&bracketed.0, bracketed.2.to_bits()), "the pressure search's override changed no bit");
    let fine = baseline_dig(&mut c, r520s(0, RevisionOverrides { physics_step_s: Some(0.002), ..none() }), 3).await;
    assert_ne!(latest.0, fine.0, "the physics step's override changed no bit");
    // The ALC's dig timeout: the preset's own 40 s changes no bit; 1 s gives up.
    let own = baseline_dig(&mut c, r520s(0, RevisionOverrides { alc_dig_timeout_s: Some(40.0), ..none() }), 3).await;
    assert_eq!(latest, own, "the R520S Case 2 preset's own dig timeout changed the dig");
    let short = baseline_dig(&mut c, r520s(0, RevisionOverrides { alc_dig_timeout_s: Some(1.0), ..none() }), 3).await;
    assert!(short.1.contains("dig timed out"), "a 1 s dig timeout: {:?} {} kg", short.1, short.2);
    for (what, d) in [("latest", &latest), ("bracketed", &bracketed), ("2 ms", &fine)] {
        assert!(d.1.is_empty() && d.2 > 100.0, "{what}: the ALC's dig failed or weighed nothing: {:?} {} kg", d.1, d.2);
    }
    // Revision 1 is the plant's own defaults: 2 ms, every step, the bracketed search.
    assert_eq!(
        baseline_dig(&mut c, r520s(1, none()), 3).await,
        baseline_dig(&mut c, r520s(1, RevisionOverrides { physics_step_s: Some(0.0), free_air_steps: Some(1), ..none() }), 3).await
    );
}

#[tokio::test]
async fn evaluate_runs_the_latest_revisions_plant_unless_asked_and_refuses_env_knobs() {
    let s = start(Limits::default()).await;
    let mut c = client(&s).await;
    let key = |e: &[loader_gym_episode::Episode]| {
        e.iter().map(|e| (e.metrics.seed, e.metrics.dig_time_s, e.metrics.payload_weighed_kg)).collect::<Vec<_>>()
    };
    let got = |eps: &[pb::EvaluateEpisode]| eps.iter().map(|g| (g.seed, g.dig_time_s, g.payload_weighed_kg)).collect::<Vec<_>>();
    let latest_plant = r520s_case2_harness(|p| {
        p.dt_s = 0.004;
        p.free_air_steps = 2;
        p.pressure_solve = PressureSolve::Newton;
    });
    let rev1_plant = r520s_case2_harness(|_| {});
    assert_ne!(key(&latest_plant), key(&rev1_plant));
    assert_eq!(got(&evaluate_all(&mut c, r520s_case2_evaluation()).await.unwrap()), key(&latest_plant));
    let rev1 = pb::EvaluateRequest { revision: 1, ..r520s_case2_evaluation() };
    assert_eq!(got(&evaluate_all(&mut c, rev1).await.unwrap()), key(&rev1_plant));
    let bracketed = pb::EvaluateRequest {
        overrides: Some(RevisionOverrides { pressure_solve: Some("bracketed".into()), ..Default::default() }),
        ..r520s_case2_evaluation()
    };
    let want = r520s_case2_harness(|p| {
        p.dt_s = 0.004;
        p.free_air_steps = 2;
    });
    assert_eq!(got(&evaluate_all(&mut c, bracketed).await.unwrap()), key(&want));

    let env_knob = pb::EvaluateRequest {
        overrides: Some(RevisionOverrides { alc_pose_timeout_s: Some(20.0), ..Default::default() }),
        ..r520s_case2_evaluation()
    };
    let e = c.evaluate(env_knob).await.unwrap_err();
    assert_invalid(&e, "overrides.alc_pose_timeout_s: an env knob; allowed here only free_air_steps, pressure_solve, physics_step_s");
    let dig_knob = pb::EvaluateRequest {
        overrides: Some(RevisionOverrides { alc_dig_timeout_s: Some(90.0), ..Default::default() }),
        ..r520s_case2_evaluation()
    };
    let e = c.evaluate(dig_knob).await.unwrap_err();
    assert_invalid(&e, "overrides.alc_dig_timeout_s: an env knob; allowed here only free_air_steps, pressure_solve, physics_step_s");
    let e = c.evaluate(pb::EvaluateRequest { revision: 99, ..r520s_case2_evaluation() }).await.unwrap_err();
    assert_eq!(bad_request_field(&e), "revision");
}
