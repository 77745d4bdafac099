//! The field study's findings, each asserted over a batch of seeded digs of the ALC
//! (or a baseline) on the plant with the study's variability: failures from physical
//! causes, the spread of payloads, the R520S's and ST14's trends. The seeds are the
//! report's (1, 2, ...); the field's figures are in `loader_gym_report::FIELD_R520S`.

use std::sync::Arc;

use loader_gym_controllers::{AdmittanceLaw, AlcParams, Cause, DigLaw, DigMetrics, Failure, Outcome, Summary, alc_preset, entry_pose};
use loader_gym_episode::{EpisodeOptions, Randomisation, StudySetup, run_batch};
use loader_gym_plant::{MachineParams, PlantParams, machine_preset, pile_preset};

fn plant(machine: &MachineParams, pile: &str) -> Arc<PlantParams> {
    let mut p = PlantParams::new(machine.clone(), pile_preset(pile).unwrap());
    p.initial.lip_to_toe_m = 1.5;
    Arc::new(p)
}

fn digs_in(
    machine: &str,
    pile: &str,
    n: u64,
    edit: impl Fn(&mut AlcParams),
    policy: &str,
    randomisation: Randomisation,
) -> Vec<DigMetrics> {
    let m = machine_preset(machine).unwrap();
    let mut p = alc_preset(&m, policy).unwrap();
    edit(&mut p);
    let time_limit_s = StudySetup::of(&m).unwrap().episode_time_limit_s;
    let opts =
        EpisodeOptions { control_period_s: p.control_period_s, time_limit_s, record_trace: false, randomisation: Some(randomisation) };
    let seeds: Vec<u64> = (1..=n).collect();
    run_batch(&plant(&m, pile), &loader_gym_controllers::Alc::new(p), &seeds, 2, &opts).into_iter().map(|e| e.metrics).collect()
}

fn digs(machine: &str, pile: &str, n: u64, edit: impl Fn(&mut AlcParams), policy: &str) -> Vec<DigMetrics> {
    digs_in(machine, pile, n, edit, policy, Randomisation::study(1.5))
}

fn r520s(policy: &str) -> Vec<DigMetrics> {
    digs("r520s", "queens_limestone", 40, |_| {}, policy)
}

fn set_target(p: &mut AlcParams, value: f64) {
    if let DigLaw::Admittance { law: AdmittanceLaw::TwoSidedP { target, .. }, .. } = &mut p.law {
        *target = value;
    }
}

/// The field's R520S saturated digs: payload sd over successful digs [kg] (paper, Table 2).
const FIELD_SATURATED_MD_SD_KG: f64 = 254.0;

#[test]
fn r520s_every_policy_fails_in_some_digs_and_fewer_than_a_third_by_physical_causes() {
    for policy in ["saturated", "case1", "case2"] {
        let d = r520s(policy);
        let failed: Vec<&DigMetrics> = d.iter().filter(|m| !m.success()).collect();
        assert!(!failed.is_empty() && failed.len() * 3 < d.len(), "{policy}: {} of {} failed", failed.len(), d.len());
        for f in failed {
            let cause = f.cause.unwrap_or_else(|| panic!("{policy} seed {}: a failure without a mechanism", f.seed));
            assert!(!matches!(cause, Cause::PlantEnded | Cause::Timeout), "{policy} seed {}: {}", f.seed, f.outcome_label());
        }
        // Entry fails by what the bucket met: the floor or spill in front of the toe.
        assert!(d.iter().any(|m| matches!(m.cause, Some(Cause::FloorStrike | Cause::Spillage))), "{policy}");
    }
}

#[test]
fn r520s_saturated_payload_spreads_like_the_fields_and_far_more_than_the_pis_which_loads_more() {
    let sat = Summary::of(&r520s("saturated")).payload_weighed_kg;
    let pi = Summary::of(&r520s("case2")).payload_weighed_kg;
    let field = FIELD_SATURATED_MD_SD_KG;
    assert!(sat.sd > field / 1.5 && sat.sd < field * 1.5, "saturated sd {} vs field {field}", sat.sd);
    assert!(sat.sd >= 1.5 * pi.sd, "saturated sd {} vs PI sd {}", sat.sd, pi.sd);
    assert!(pi.mean > sat.mean, "PI {} vs saturated {}", pi.mean, sat.mean);
}

#[test]
fn r520s_one_sided_p_digs_at_least_twice_as_long_as_saturated() {
    let (p1, sat) = (Summary::of(&r520s("case1")).dig_time_s, Summary::of(&r520s("saturated")).dig_time_s);
    assert!(p1.mean >= 2.0 * sat.mean, "Case 1 {p1:?} vs saturated {sat:?}");
}

#[test]
fn stuck_handling_reengages_the_pile_and_lets_a_stalled_one_sided_p_curl_on() {
    // Without the neutral-and-forward loops the one-sided P law stalls where fS falls
    // below fT; with them, the machine springs back off the pile and meets it again
    // with momentum, penetrating further each time, until fS passes the target and
    // the bucket curls on. Same seeds: digs that stall without loops and finish with.
    let with = digs("r520s", "queens_limestone", 40, |_| {}, "case1");
    let without = digs("r520s", "queens_limestone", 40, |p| p.stuck.max_loops = 0, "case1");
    let rescued: Vec<&DigMetrics> = with
        .iter()
        .zip(&without)
        .filter(|(w, wo)| w.success() && wo.outcome == Outcome::Failed(Failure::Stalled))
        .map(|(w, _)| w)
        .collect();
    assert!(rescued.len() >= 2, "digs rescued by stuck handling: {}", rescued.len());
    assert!(rescued.iter().all(|m| m.stuck_loops > 0));
    assert!(Summary::of(&with).success_rate > Summary::of(&without).success_rate);
    assert!(without.iter().any(|m| m.cause == Some(Cause::LawStall)), "without loops the law's own stall shows");
}

#[test]
fn r520s_case1_gain_sweep_goes_from_saturated_to_unsaturated() {
    let sat_at = |gain: f64| {
        let d = digs(
            "r520s",
            "queens_limestone",
            12,
            |p| {
                if let DigLaw::Admittance { law: AdmittanceLaw::OneSidedP { kp, .. }, .. } = &mut p.law {
                    *kp = gain;
                }
            },
            "case1",
        );
        Summary::of(&d).saturation_fraction.mean
    };
    let (hi, mid, lo) = (sat_at(1e-5), sat_at(5e-6), sat_at(1e-6));
    assert!(hi > mid && mid > lo, "{hi} {mid} {lo}");
    assert!(lo < 0.1, "kp = 1e-6 should not saturate: {lo}");
}

#[test]
fn st14_lower_targets_dig_longer_and_the_lowest_runs_out_of_time() {
    let by_target: Vec<Vec<DigMetrics>> =
        [11e6, 10e6, 9e6].iter().map(|&t| digs("st14", "drift165_granite", 20, |p| set_target(p, t), "case3")).collect();
    let s: Vec<Summary> = by_target.iter().map(|d| Summary::of(d)).collect();
    let td: Vec<f64> = s.iter().map(|s| s.dig_time_s.mean).collect();
    assert!(td[0] < td[1] && td[1] < td[2], "dig times {td:?}");
    let sat: Vec<f64> = s.iter().map(|s| s.saturation_fraction.mean).collect();
    assert!(sat[0] > sat[1] && sat[1] >= sat[2], "saturation falls with the target: {sat:?}");
    assert!(s[0].success_rate >= 0.8, "{:?}", s[0]);
    assert!(s[2].success_rate <= 0.5, "the lowest target should fail often: {:?}", s[2]);
    // Not the field's stall (error driven to zero): the lowest target's digs are slow,
    // still curling when the 20 s dig timeout ends them, and given 90 s they finish
    // (#46 item 5: a timeout decides these outcomes on this plant).
    let failed = by_target[2].iter().filter(|m| !m.success()).count();
    let timeouts = by_target[2].iter().filter(|m| m.cause == Some(Cause::Timeout)).count();
    assert!(timeouts * 2 > failed, "the lowest target's failures are timeouts: {timeouts} of {failed}");
    let long = Summary::of(&digs(
        "st14",
        "drift165_granite",
        20,
        |p| {
            set_target(p, 9e6);
            p.dig_timeout_s = 90.0;
        },
        "case3",
    ));
    assert!(long.success_rate >= 0.8, "given 90 s the lowest target's digs finish: {:?}", long.success_rate);
}

#[test]
fn st14_doubling_the_admittance_gain_saturates_the_valve_most_of_the_time() {
    let base = Summary::of(&digs("st14", "drift165_granite", 20, |_| {}, "case3"));
    let doubled = Summary::of(&digs(
        "st14",
        "drift165_granite",
        20,
        |p| {
            if let DigLaw::Admittance { law: AdmittanceLaw::TwoSidedP { kp, .. }, .. } = &mut p.law {
                *kp *= 2.0;
            }
        },
        "case3",
    ));
    assert!(base.saturation_fraction.mean < 0.2, "{:?}", base.saturation_fraction);
    assert!(doubled.saturation_fraction.mean > 0.6, "{:?}", doubled.saturation_fraction);
}

#[test]
fn st14_the_operator_is_slower_lighter_and_more_variable_than_the_alc() {
    let op = Summary::of(&digs("st14", "drift165_granite", 40, |_| {}, "operator"));
    let alc = Summary::of(&digs("st14", "drift165_granite", 40, |_| {}, "case3"));
    assert!(op.dig_time_s.mean > 1.1 * alc.dig_time_s.mean, "td operator {:?} vs ALC {:?}", op.dig_time_s, alc.dig_time_s);
    assert!(
        op.payload_weighed_kg.mean < alc.payload_weighed_kg.mean,
        "Md operator {:?} vs ALC {:?}",
        op.payload_weighed_kg,
        alc.payload_weighed_kg
    );
    assert!(
        op.payload_weighed_kg.sd > alc.payload_weighed_kg.sd,
        "sd operator {:?} vs ALC {:?}",
        op.payload_weighed_kg,
        alc.payload_weighed_kg
    );
}

#[test]
fn st14_denser_granite_loads_more_than_limestone() {
    let granite = Summary::of(&digs("st14", "drift165_granite", 40, |_| {}, "case3"));
    let limestone = Summary::of(&digs("st14", "drift159_limestone", 40, |_| {}, "case3"));
    assert!(pile_preset("drift165_granite").unwrap().rock_density_kg_m3 > pile_preset("drift159_limestone").unwrap().rock_density_kg_m3);
    assert!(
        granite.payload_weighed_kg.mean > limestone.payload_weighed_kg.mean,
        "granite {:?} vs limestone {:?}",
        granite.payload_weighed_kg,
        limestone.payload_weighed_kg
    );
}

#[test]
fn a_low_entry_that_strikes_the_floor_never_triggers_the_controller() {
    for (machine, pile, policy) in [("r520s", "queens_limestone", "case2"), ("st14", "drift165_granite", "case3")] {
        let m = machine_preset(machine).unwrap();
        let low = |p: &mut AlcParams| p.entry_pose = entry_pose(&m, -0.05);
        // The nominal plant: every such dig presses the bucket into the floor.
        let nominal = digs_in(machine, pile, 6, low, policy, Randomisation::nominal(1.5));
        assert!(
            nominal.iter().all(|d| d.outcome == Outcome::Failed(Failure::EntryForceNotReached) && d.cause == Some(Cause::FloorStrike)),
            "{machine}: {nominal:?}"
        );
        assert!(nominal.iter().all(|d| d.dig_time_s.is_none()));
        // With the study's variability a soft floor or a sensor offset saves some; most still fail.
        let varied = digs(machine, pile, 12, low, policy);
        let failed = varied.iter().filter(|d| d.outcome == Outcome::Failed(Failure::EntryForceNotReached)).count();
        assert!(failed * 2 > varied.len(), "{machine}: {failed} of {} failed at entry", varied.len());
    }
}

#[test]
fn the_expert_operator_pumps_by_feel_and_finishes_most_digs_on_both_machines() {
    for (machine, pile) in [("r520s", "queens_limestone"), ("st14", "drift165_granite")] {
        let s = Summary::of(&digs(machine, pile, 20, |_| {}, "expert"));
        assert!(s.success_rate >= 2.0 / 3.0, "{machine}: {:?}", s.success_rate);
        // Bang-bang pumping at a duty set by the force felt: neither always open nor shut.
        let sat = s.saturation_fraction.mean;
        assert!(sat > 0.2 && sat < 0.7, "{machine}: valve fully open {:.0} % of the dig", 100.0 * sat);
    }
}
