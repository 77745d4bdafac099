//! The study's ALC on the multiscale pile, as the rock-pile issue asks: ST14 Case 3
//! at 11 MN on the Drift 165 granite pile, the study's setup, ten seeds: at least 8
//! of 10 digs weighed, the mean weighed payload at least 10 t (75 % of the field's
//! lower 13.4 t) and at most the bucket's heaped capacity; R520S Case 2 on the
//! Queen's pile at 0.6 t or more. The ST14 on both coarse layers: rapier's hulls at
//! the field's fragment sizes, and the sphere solver at the speed bench's x0.34
//! (1,019 bodies); the R520S on spheres at the field's sizes (its 800 fragments;
//! rapier's hulls build for about 30 s per family, too long for the suite:
//! `episode/examples/multiscale_alc.rs` runs it).

use std::sync::Arc;

use loader_gym_controllers::{AdmittanceLaw, Alc, DigLaw, Outcome, Summary, alc_preset};
use loader_gym_episode::{EpisodeOptions, StudySetup, run_batch};
use loader_gym_plant::pile::CoarseSolver;
use loader_gym_plant::{PileModel, PlantParams};

/// Ten study digs of `policy` (Case 3 at `target_n` if given) on the multiscale pile
/// as `configure` leaves it: the digs weighed, the mean weighed payload [kg] and the
/// bucket's heaped capacity at the pile's bulk density [kg].
fn study(machine: &str, policy: &str, target_n: Option<f64>, configure: impl Fn(&mut PlantParams)) -> (usize, f64, f64) {
    let mut pp = StudySetup::named(machine).unwrap().plant_params(PileModel::Multiscale);
    configure(&mut pp);
    let mut alc = alc_preset(&pp.machine, policy).unwrap();
    if let Some(t) = target_n {
        let DigLaw::Admittance { law: AdmittanceLaw::TwoSidedP { target, .. }, .. } = &mut alc.law else { panic!("Case 3 is two-sided P") };
        *target = t;
    }
    let opts = EpisodeOptions { control_period_s: alc.control_period_s, time_limit_s: 60.0, record_trace: false, randomisation: None };
    let seeds: Vec<u64> = (1..=10).collect();
    let heaped_kg = pp.machine.bucket.heaped_volume_m3 * pp.pile.nominal_bulk_density();
    let eps = run_batch(&Arc::new(pp), &Alc::new(alc), &seeds, 2, &opts);
    let metrics: Vec<_> = eps.into_iter().map(|e| e.metrics).collect();
    for m in &metrics {
        eprintln!(
            "{machine} seed {}: {} td {:?} Md {:?} true {:.0}",
            m.seed, m.outcome, m.dig_time_s, m.payload_weighed_kg, m.payload_true_kg
        );
    }
    let ok = metrics.iter().filter(|m| m.outcome == Outcome::Success).count();
    (ok, Summary::of(&metrics).payload_weighed_kg.mean, heaped_kg)
}

#[test]
fn the_st14_alc_at_11_mn_loads_field_payloads_on_the_multiscale_pile() {
    let (ok, md, heaped_kg) = study("st14", "case3", Some(11e6), |_| {});
    assert!(ok >= 8, "{ok} of 10 digs weighed");
    assert!(md >= 10_000.0 && md <= heaped_kg, "Md {md:.0} kg (heaped {heaped_kg:.0} kg)");
}

#[test]
fn both_machines_load_field_payloads_on_the_sphere_layer() {
    let (ok, md, heaped_kg) = study("st14", "case3", Some(11e6), |p| {
        p.multiscale.coarse_solver = CoarseSolver::Spheres;
        p.multiscale.body_size_scale = 0.34;
    });
    assert!(ok >= 8, "ST14: {ok} of 10 digs weighed");
    assert!(md >= 10_000.0 && md <= heaped_kg, "ST14: Md {md:.0} kg (heaped {heaped_kg:.0} kg)");
    let (ok, md, heaped_kg) = study("r520s", "case2", None, |p| p.multiscale.coarse_solver = CoarseSolver::Spheres);
    assert!(ok >= 8, "R520S: {ok} of 10 digs weighed");
    assert!(md >= 600.0 && md <= heaped_kg, "R520S: Md {md:.0} kg (heaped {heaped_kg:.0} kg)");
}
