//! The plant's variability: each source is drawn from the episode seed (the same seed
//! gives the same plant), off gives the nominal plant (every seed alike), and each
//! source on its own changes what a dig meets.

mod common;

use common::{params, saturated_dig_varied};
use loader_gym_plant::{Variation, pile_preset};

fn only(source: &str) -> Variation {
    let mut v = Variation::NOMINAL;
    match source {
        "entry" => v.entry = 1.0,
        "floor" => v.floor = 1.0,
        "face" => v.face = 1.0,
        "spillage" => v.spillage = 1.0,
        "heterogeneity" => v.heterogeneity = 1.0,
        "sensors" => v.sensors = 1.0,
        other => panic!("{other}"),
    }
    v
}

#[test]
fn the_nominal_plant_is_the_same_for_every_seed_and_the_study_plant_is_not() {
    for (machine, pile) in [("r520s", "queens_limestone"), ("st14", "drift165_granite")] {
        let nominal: Vec<_> = (1..=3).map(|s| saturated_dig_varied(params(machine, pile), s, 0.0, &Variation::NOMINAL).trace).collect();
        assert!(nominal.windows(2).all(|w| w[0] == w[1]), "{machine}: nominal digs differ by seed");
        let study: Vec<_> = (1..=3).map(|s| saturated_dig_varied(params(machine, pile), s, 0.0, &Variation::STUDY).trace).collect();
        assert!(study.windows(2).all(|w| w[0] != w[1]), "{machine}: study digs repeat across seeds");
        assert_eq!(
            study[0],
            saturated_dig_varied(params(machine, pile), 1, 0.0, &Variation::STUDY).trace,
            "{machine}: same seed, same dig"
        );
    }
}

#[test]
fn each_variability_source_on_its_own_changes_the_dig_between_seeds() {
    let p = params("r520s", "queens_limestone");
    for source in Variation::SOURCES {
        let digs: Vec<_> = (1..=6).map(|s| saturated_dig_varied(p.clone(), s, 0.5, &only(source)).trace).collect();
        assert!(digs.windows(2).any(|w| w[0] != w[1]), "{source} alone does not change anything between seeds");
    }
}

#[test]
fn a_spread_multiplier_of_two_spreads_the_payload_more_than_one() {
    // Heterogeneity: the payload of the same scripted dig over seeds.
    let spread = |k: f64| {
        let v = Variation { heterogeneity: k, ..Variation::NOMINAL };
        let m: Vec<f64> = (1..=12).map(|s| saturated_dig_varied(params("r520s", "queens_limestone"), s, 0.5, &v).payload_kg).collect();
        let mean = m.iter().sum::<f64>() / m.len() as f64;
        (m.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (m.len() - 1) as f64).sqrt()
    };
    let (none, one, two) = (spread(0.0), spread(1.0), spread(2.0));
    assert!(none < 1e-9 && one > 10.0 && two > one, "payload sd: off {none}, x1 {one}, x2 {two}");
    assert!(pile_preset("queens_limestone").unwrap().cohesion_log_sd > 0.0);
}
