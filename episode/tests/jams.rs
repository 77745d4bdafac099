//! Fragment jams (`PileParams::jam`) give saturated digging the field's long tail
//! by a mechanism: the bucket held motionless at its relief until the jam's rock
//! gives way, then curling on to breakout. Without jams no saturated dig is long.

use std::sync::Arc;

use loader_gym_controllers::{Alc, Phase, alc_preset};
use loader_gym_episode::{Randomisation, Simulator, StudySetup};
use loader_gym_plant::{PlantParams, jam_preset, pile_preset, r520s};

/// One saturated study dig: (dig time, time the bucket stood at the supply's relief,
/// stalled or creeping under 4 mm/s, while digging) [s], or None when it failed.
fn dig(params: &Arc<PlantParams>, rnd: &Randomisation, seed: u64) -> Option<(f64, f64)> {
    let p = alc_preset(&params.machine, "saturated").unwrap();
    let period = p.control_period_s;
    let mut sim = Simulator::new(params.clone(), Alc::new(p), period, seed).unwrap();
    let (initial, variation) = rnd.draw(seed, &params.initial);
    sim.reset_varied(seed, &initial, &variation);
    let relief = params.machine.supply.max_pressure();
    let (mut entry, mut at_relief) = (None, 0.0);
    while sim.time() < 90.0 {
        let cmd = sim.act();
        let phase = sim.phase();
        if phase.is_digging() {
            entry.get_or_insert(sim.time());
            let t = sim.truth();
            // Stalled, or creeping slower than the ALC's stuck tolerance, at the relief.
            if t.supply_pa >= 0.99 * relief && t.bucket_velocity_mps.abs() < 0.004 {
                at_relief += period;
            }
        }
        if phase == Phase::WeighPose {
            return entry.map(|e| (sim.time() - e, at_relief));
        }
        if phase.is_terminal() || sim.step(&cmd).is_err() {
            return None;
        }
    }
    None
}

fn digs(jams: bool) -> Vec<(f64, f64)> {
    let m = r520s();
    let setup = StudySetup::of(&m).unwrap();
    let mut pile = pile_preset("queens_limestone").unwrap();
    pile.jam = if jams { jam_preset(&pile.name) } else { None };
    let mut pp = PlantParams::new(m, pile);
    pp.initial.lip_to_toe_m = setup.lip_to_toe_m;
    let params = Arc::new(pp);
    let rnd = Randomisation::study(setup.lip_to_toe_m);
    (1..=40).filter_map(|seed| dig(&params, &rnd, seed)).collect()
}

#[test]
fn jams_hold_some_saturated_digs_at_the_relief_and_they_finish() {
    let with = digs(true);
    let long: Vec<&(f64, f64)> = with.iter().filter(|(td, _)| *td > 3.0).collect();
    assert!(with.len() >= 30, "{} of 40 digs finished", with.len());
    assert!(long.len() * 10 >= with.len(), "{} of {} over 3 s", long.len(), with.len());
    // The long ones spent most of their extra time at the relief, not crawling.
    for (td, relief) in &long {
        assert!(*relief > 0.5 * (td - 1.6), "td {td:.2} s, {relief:.2} s at the relief");
    }
    let without = digs(false);
    assert!(without.iter().all(|(td, _)| *td < 2.5), "{without:?}");
}
