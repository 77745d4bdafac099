//! The field study's qualitative findings, each asserted over a batch of seeded digs
//! of the ALC (or a baseline) on the plant.

use std::sync::Arc;

use loader_gym_controllers::{AdmittanceLaw, Alc, AlcParams, DigLaw, DigMetrics, Failure, Outcome, Summary, alc_preset, entry_pose};
use loader_gym_episode::{EpisodeOptions, run_batch};
use loader_gym_plant::{MachineParams, PlantParams, machine_preset, pile_preset};

fn plant(machine: &MachineParams, pile: &str) -> Arc<PlantParams> {
    let mut p = PlantParams::new(machine.clone(), pile_preset(pile).unwrap());
    p.initial.lip_to_toe_m = 1.5;
    Arc::new(p)
}

fn digs(machine: &str, pile: &str, n: u64, edit: impl Fn(&mut AlcParams), policy: &str) -> Vec<DigMetrics> {
    let m = machine_preset(machine).unwrap();
    let mut p = alc_preset(&m, policy).unwrap();
    edit(&mut p);
    let opts = EpisodeOptions { control_period_s: p.control_period_s, time_limit_s: 90.0, record_trace: false, randomisation: None };
    let seeds: Vec<u64> = (1..=n).collect();
    run_batch(&plant(&m, pile), &Alc::new(p), &seeds, 2, &opts).into_iter().map(|e| e.metrics).collect()
}

fn set_target(p: &mut AlcParams, value: f64) {
    if let DigLaw::Admittance { law: AdmittanceLaw::TwoSidedP { target, .. }, .. } = &mut p.law {
        *target = value;
    }
}

#[test]
fn r520s_pi_alc_loads_more_and_more_consistently_than_saturated_digging() {
    let pi = Summary::of(&digs("r520s", "queens_limestone", 30, |_| {}, "case2"));
    let sat = Summary::of(&digs("r520s", "queens_limestone", 30, |_| {}, "saturated"));
    assert!(pi.success_rate >= 0.9 && sat.success_rate >= 0.9, "{pi:?} {sat:?}");
    let (m_pi, m_sat) = (pi.payload_weighed_kg, sat.payload_weighed_kg);
    assert!(m_pi.mean > 1.15 * m_sat.mean, "payload PI {m_pi:?} vs saturated {m_sat:?}");
    // Consistency as relative dispersion (coefficient of variation).
    assert!(m_pi.sd / m_pi.mean < m_sat.sd / m_sat.mean, "CV PI {m_pi:?} vs saturated {m_sat:?}");
}

#[test]
fn r520s_one_sided_p_digs_much_longer_than_saturated() {
    let p1 = digs("r520s", "queens_limestone", 30, |_| {}, "case1");
    let sat = digs("r520s", "queens_limestone", 30, |_| {}, "saturated");
    // Time in the dig phase, to breakout or to the dig's failure, median over digs.
    let median = |d: &[DigMetrics]| {
        let mut t: Vec<f64> = d.iter().map(|m| m.digging_s).collect();
        t.sort_by(f64::total_cmp);
        t[t.len() / 2]
    };
    let (m1, ms) = (median(&p1), median(&sat));
    assert!(m1 > 3.0 * ms, "Case 1 digs {m1} s vs saturated {ms} s");
    // The Case 1 digs that reach breakout take several times as long as saturated ones.
    let ok = Summary::of(&p1);
    let sat_td = Summary::of(&sat).dig_time_s.mean;
    assert!(ok.dig_time_s.n >= 3 && ok.dig_time_s.mean > 3.0 * sat_td, "Case 1 {:?} vs saturated {sat_td}", ok.dig_time_s);
    // Its known failure mode: the dig stalls once fS falls to fT (ef -> 0, vA -> 0).
    let stalled = p1.iter().filter(|d| d.outcome == Outcome::Failed(Failure::Stalled)).count();
    assert!(stalled > 0 && sat.iter().all(|d| d.success()), "stalled {stalled}");
}

#[test]
fn r520s_case1_gain_sweep_goes_from_saturated_to_unsaturated() {
    let sat_at = |gain: f64| {
        let d = digs(
            "r520s",
            "queens_limestone",
            10,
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
    assert!(lo < 0.05, "kp = 1e-6 should not saturate: {lo}");
}

#[test]
fn st14_lower_targets_dig_longer_and_the_lowest_stall() {
    let by_target: Vec<Summary> =
        [11e6, 10e6, 9e6].iter().map(|&t| Summary::of(&digs("st14", "drift165_granite", 12, |p| set_target(p, t), "case3"))).collect();
    let td: Vec<f64> = by_target.iter().map(|s| s.dig_time_s.mean).collect();
    assert!(td[0] < td[1] && td[1] < td[2], "dig times {td:?}");
    let sat: Vec<f64> = by_target.iter().map(|s| s.saturation_fraction.mean).collect();
    assert!(sat[0] > sat[2], "saturation falls with the target: {sat:?}");
    assert!(by_target[0].success_rate >= 0.9, "{:?}", by_target[0]);
    assert!(by_target[2].success_rate <= 0.7, "the lowest target should fail often: {:?}", by_target[2]);
}

#[test]
fn st14_doubling_the_admittance_gain_saturates_the_valve_most_of_the_time() {
    let base = Summary::of(&digs("st14", "drift165_granite", 12, |_| {}, "case3"));
    let doubled = Summary::of(&digs(
        "st14",
        "drift165_granite",
        12,
        |p| {
            if let DigLaw::Admittance { law: AdmittanceLaw::TwoSidedP { kp, .. }, .. } = &mut p.law {
                *kp *= 2.0;
            }
        },
        "case3",
    ));
    assert!(base.saturation_fraction.mean < 0.2, "{:?}", base.saturation_fraction);
    assert!(doubled.saturation_fraction.mean > 0.7, "{:?}", doubled.saturation_fraction);
}

#[test]
fn a_low_entry_that_strikes_the_floor_never_triggers_the_controller() {
    for (machine, pile, policy) in [("r520s", "queens_limestone", "case2"), ("st14", "drift165_granite", "case3")] {
        let m = machine_preset(machine).unwrap();
        let low = digs(machine, pile, 6, |p| p.entry_pose = entry_pose(&m, -0.05), policy);
        assert!(low.iter().all(|d| d.outcome == Outcome::Failed(Failure::EntryForceNotReached)), "{machine}: {low:?}");
        assert!(low.iter().all(|d| d.dig_time_s.is_none()));
    }
}
