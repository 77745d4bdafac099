//! The study's ALC on the multiscale pile, as the rock-pile issue asks: ST14 Case 3
//! at 11 MN on the Drift 165 granite pile, the study's setup, ten seeds: at least 8
//! of 10 digs weighed, the mean weighed payload at least 10 t (75 % of the field's
//! lower 13.4 t) and at most the bucket's heaped capacity. (The R520S's half, Case 2
//! on the Queen's pile at 0.6 t or more, builds its 800-fragment pile for about 30 s
//! per family, too long for the suite: `episode/examples/multiscale_alc.rs` runs
//! it.)

use std::sync::Arc;

use loader_gym_controllers::{AdmittanceLaw, Alc, DigLaw, Outcome, Summary, alc_preset};
use loader_gym_episode::{EpisodeOptions, StudySetup, run_batch};
use loader_gym_plant::PileModel;

#[test]
fn the_st14_alc_at_11_mn_loads_field_payloads_on_the_multiscale_pile() {
    let pp = StudySetup::named("st14").unwrap().plant_params(PileModel::Multiscale);
    let mut alc = alc_preset(&pp.machine, "case3").unwrap();
    let DigLaw::Admittance { law: AdmittanceLaw::TwoSidedP { target, .. }, .. } = &mut alc.law else { panic!("Case 3 is two-sided P") };
    *target = 11e6;
    let opts = EpisodeOptions { control_period_s: alc.control_period_s, time_limit_s: 60.0, record_trace: false, randomisation: None };
    let seeds: Vec<u64> = (1..=10).collect();
    let heaped_kg = pp.machine.bucket.heaped_volume_m3 * pp.pile.nominal_bulk_density();
    let eps = run_batch(&Arc::new(pp), &Alc::new(alc), &seeds, 2, &opts);
    let metrics: Vec<_> = eps.into_iter().map(|e| e.metrics).collect();
    for m in &metrics {
        eprintln!("seed {}: {} td {:?} Md {:?} true {:.0}", m.seed, m.outcome, m.dig_time_s, m.payload_weighed_kg, m.payload_true_kg);
    }
    let ok = metrics.iter().filter(|m| m.outcome == Outcome::Success).count();
    let s = Summary::of(&metrics);
    assert!(ok >= 8, "{ok} of 10 digs weighed");
    assert!(
        s.payload_weighed_kg.mean >= 10_000.0 && s.payload_weighed_kg.mean <= heaped_kg,
        "Md {:.0} kg (heaped {heaped_kg:.0} kg)",
        s.payload_weighed_kg.mean
    );
}
