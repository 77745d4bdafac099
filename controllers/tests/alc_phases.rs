//! The ALC's state machine, driven by synthetic sensor readings.

use loader_gym_controllers::{Alc, Failure, Phase, Policy, alc_preset};
use loader_gym_plant::{Gear, Readings, r520s};

fn alc() -> Alc {
    Alc::new(alc_preset(&r520s(), "case2").unwrap())
}

fn at(t: f64, boom_ext: f64, bucket_ext: f64, force: f64) -> Readings {
    Readings {
        time_s: t,
        boom_extension_m: boom_ext,
        bucket_extension_m: bucket_ext,
        boom_force: force,
        payload_estimate_kg: 812.0,
        ..Default::default()
    }
}

#[test]
fn a_full_cycle_walks_through_every_phase_and_weighs() {
    let a = alc();
    let p = a.params().clone();
    let mut s = a.initial_state();
    let (eb, ek) = (p.entry_pose.boom_extension_m, p.entry_pose.bucket_extension_m);
    // Away from the entry pose: pose control, braked, neutral.
    let c = a.act(&mut s, &at(0.0, eb + 0.1, ek, 30e3));
    assert_eq!(a.phase(&s), Phase::EntryPose);
    assert!(c.boom < 0.0 && c.brake == 1.0 && c.gear == Gear::Neutral);
    // At the pose for three control steps: drive in.
    a.act(&mut s, &at(0.8, eb, ek, 30e3));
    a.act(&mut s, &at(0.9, eb, ek, 30e3));
    assert_eq!(a.phase(&s), Phase::EntryPose);
    let c = a.act(&mut s, &at(1.0, eb, ek, 30e3));
    assert_eq!(a.phase(&s), Phase::Approach);
    assert_eq!((c.gear, c.brake, c.throttle), (Gear::Forward(1), 0.5, 1.0));
    // Below the entry force: still approaching.
    a.act(&mut s, &at(2.0, eb, ek, 50e3));
    assert_eq!(a.phase(&s), Phase::Approach);
    // Above it: digging, the bucket curls (fS far below the 178 kN target), boom held.
    let c = a.act(&mut s, &at(2.1, eb, ek, 60e3));
    assert_eq!(a.phase(&s), Phase::Dig);
    assert_eq!(s.entry_time(), Some(2.1));
    assert!(c.bucket > 0.5 && c.boom == 0.0 && c.gear == Gear::Forward(1));
    // Past the breakout extension: to the weighing pose.
    a.act(&mut s, &at(2.6, eb, p.breakout_extension_m + 0.001, 90e3));
    assert_eq!(a.phase(&s), Phase::WeighPose);
    assert_eq!(s.breakout_time(), Some(2.6));
    // At the weighing pose: settle, then weigh.
    let (wb, wk) = (p.weigh_pose.boom_extension_m, p.weigh_pose.bucket_extension_m);
    a.act(&mut s, &at(4.8, wb, wk, 80e3));
    a.act(&mut s, &at(4.9, wb, wk, 80e3));
    a.act(&mut s, &at(5.0, wb, wk, 80e3));
    assert_eq!(a.phase(&s), Phase::Settle);
    a.act(&mut s, &at(5.0 + p.settle_s, wb, wk, 80e3));
    assert_eq!(a.phase(&s), Phase::Weigh);
    let mut t = 5.0 + p.settle_s;
    while a.phase(&s) == Phase::Weigh {
        t += p.control_period_s;
        a.act(&mut s, &at(t, wb, wk, 80e3));
    }
    assert_eq!(a.phase(&s), Phase::Done);
    assert_eq!(a.weighed_payload(&s), Some(812.0));
}

#[test]
fn a_stuck_bucket_shifts_to_neutral_waits_and_counts() {
    let a = alc();
    let p = a.params().clone();
    let mut s = a.initial_state();
    let (eb, ek) = (p.entry_pose.boom_extension_m, p.entry_pose.bucket_extension_m);
    for t in [-0.2, -0.1, 0.0] {
        a.act(&mut s, &at(t, eb, ek, 30e3));
    }
    a.act(&mut s, &at(0.1, eb, ek, 60e3));
    assert_eq!(a.phase(&s), Phase::Dig);
    // The bucket does not move for a whole window.
    let c = a.act(&mut s, &at(0.1 + p.stuck.window_s, eb, ek, 60e3));
    assert_eq!(a.phase(&s), Phase::StuckWait);
    assert_eq!(c.gear, Gear::Neutral);
    // After the wait, forward again with one loop counted.
    let c = a.act(&mut s, &at(0.1 + p.stuck.window_s + p.stuck.neutral_wait_s, eb, ek, 60e3));
    assert_eq!(a.phase(&s), Phase::Dig);
    assert_eq!(c.gear, Gear::Forward(1));
    assert_eq!(s.stuck_loops(), 1);
}

#[test]
fn no_entry_force_within_the_approach_time_fails_the_cycle() {
    let a = alc();
    let p = a.params().clone();
    let mut s = a.initial_state();
    let (eb, ek) = (p.entry_pose.boom_extension_m, p.entry_pose.bucket_extension_m);
    for t in [0.0, 0.1, 0.2] {
        a.act(&mut s, &at(t, eb, ek, 30e3));
    }
    assert_eq!(a.phase(&s), Phase::Approach);
    a.act(&mut s, &at(p.approach_timeout_s + 0.5, eb, ek, 30e3));
    assert_eq!(a.phase(&s), Phase::Failed);
    assert_eq!(a.failure(&s), Some(Failure::EntryForceNotReached));
}
