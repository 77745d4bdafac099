//! The ALC on the rigid-fragment pile: ST14 digs complete (entry, dig, breakout,
//! weighed) with a load, and the weighed payload matches the true mass of the
//! fragments in the bucket within the weighing calibration's error on this pile
//! (measured: 3-4 % mean for the digs of the calibration report; asserted: 8 %).
//! Not yet on the R520S: its ALC runs through every phase on the coarse-grained
//! Queen's pile but breaks out nearly empty (about 30 kg), so it is not asserted.

use std::sync::Arc;

use loader_gym_controllers::{Alc, EpisodeOptions, Outcome, alc_preset, run_batch};
use loader_gym_plant::{PileModel, PlantParams, machine_preset, pile_preset};

#[test]
fn the_alc_completes_loaded_digs_on_the_st14_rock_pile() {
    for (machine, pile, policy) in [("st14", "drift165_granite", "case3")] {
        let mut p = PlantParams::new(machine_preset(machine).unwrap(), pile_preset(pile).unwrap());
        p.pile_model = PileModel::Rocks;
        p.rocks.families = 1;
        let alc = alc_preset(&p.machine, policy).unwrap();
        let opts = EpisodeOptions { control_period_s: alc.control_period_s, time_limit_s: 60.0, record_trace: false };
        let eps = run_batch(&Arc::new(p), &Alc::new(alc), &[1, 2], 2, &opts);
        for e in &eps {
            let m = &e.metrics;
            assert_eq!(m.outcome, Outcome::Success, "{machine}: {}", m.outcome);
            let weighed = m.payload_weighed_kg.unwrap();
            assert!(m.payload_true_kg > 50.0, "{machine}: the bucket came out empty ({} kg)", m.payload_true_kg);
            let err = (weighed - m.payload_true_kg).abs() / m.payload_true_kg;
            assert!(err < 0.08, "{machine}: weighed {weighed:.0} kg vs true {:.0} kg", m.payload_true_kg);
            assert!(m.dig_time_s.unwrap() > 0.5, "{machine}: td {:?}", m.dig_time_s);
        }
    }
}
