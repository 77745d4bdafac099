//! The ALC on the rigid-fragment pile, both machines: digs complete (entry, dig,
//! breakout, weighed) with a load, and the weighed payload matches the true mass of
//! the fragments in the bucket within the weighing calibration's error on this pile
//! (the calibration reports, `docs/calibration/`, give the measured errors).

use std::sync::Arc;

use loader_gym_controllers::{Alc, Outcome, alc_preset};
use loader_gym_episode::{EpisodeOptions, run_batch};
use loader_gym_plant::{PileModel, PlantParams, machine_preset, pile_preset};

#[test]
fn the_alc_completes_loaded_digs_on_the_rock_pile_for_both_machines() {
    // (machine, pile, policy, least true payload, largest weighing error)
    for (machine, pile, policy, least_kg, weigh_err) in
        [("st14", "drift165_granite", "case3", 1000.0, 0.08), ("r520s", "queens_limestone", "case2", 100.0, 0.12)]
    {
        let mut p = PlantParams::new(machine_preset(machine).unwrap(), pile_preset(pile).unwrap());
        p.pile_model = PileModel::Rocks;
        p.rocks.families = 1;
        let alc = alc_preset(&p.machine, policy).unwrap();
        let opts = EpisodeOptions { control_period_s: alc.control_period_s, time_limit_s: 60.0, record_trace: false, randomisation: None };
        let eps = run_batch(&Arc::new(p), &Alc::new(alc), &[1, 2], 2, &opts);
        for e in &eps {
            let m = &e.metrics;
            eprintln!("{machine}: {} td {:?} Md {:?} true {:.0}", m.outcome, m.dig_time_s, m.payload_weighed_kg, m.payload_true_kg);
            assert_eq!(m.outcome, Outcome::Success, "{machine}: {}", m.outcome);
            let weighed = m.payload_weighed_kg.unwrap();
            assert!(m.payload_true_kg > least_kg, "{machine}: the bucket came out nearly empty ({} kg)", m.payload_true_kg);
            let err = (weighed - m.payload_true_kg).abs() / m.payload_true_kg;
            assert!(err < weigh_err, "{machine}: weighed {weighed:.0} kg vs true {:.0} kg", m.payload_true_kg);
            assert!(m.dig_time_s.unwrap() > 0.5, "{machine}: td {:?}", m.dig_time_s);
        }
    }
}
