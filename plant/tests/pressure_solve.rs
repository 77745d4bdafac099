//! The supply's two pressure searches (`PlantParams::pressure_solve`): Newton's method
//! from the last step's pressure finds each step's pressure to the same 1 Pa as the
//! bracketed search, so a machine driven through free air, into the pile and up
//! again follows the same trajectory, to the tolerance, not to the bit.

use loader_gym_plant::{Command, Gear, Plant, PlantParams, PressureSolve, Truth, machine_preset, pile_preset};

/// Drives in with the boom and the bucket moving at part openings, digs, lifts at
/// part throttle and lowers; the truth after every 20 ms.
fn script(machine: &str, pile: &str, solve: PressureSolve) -> Vec<Truth> {
    let mut p = PlantParams::new(machine_preset(machine).unwrap(), pile_preset(pile).unwrap());
    p.pressure_solve = solve;
    let mut plant = Plant::new(p, 3).unwrap();
    let drive = Command { throttle: 0.6, gear: Gear::Forward(1), ..Default::default() };
    let phases = [
        (Command { boom: 0.5, bucket: -0.3, ..drive }, 2.0),
        (Command { boom: -0.3, bucket: 0.2, ..drive }, 2.0),
        (Command { boom: 0.4, bucket: 0.7, ..drive }, 5.0),
        (Command { boom: 1.0, bucket: 0.3, throttle: 0.3, gear: Gear::Neutral, brake: 1.0 }, 4.0),
        (Command { boom: -0.5, bucket: -1.0, throttle: 0.3, gear: Gear::Neutral, brake: 1.0 }, 2.0),
    ];
    let mut truths = Vec::new();
    for (cmd, seconds) in phases {
        for _ in 0..(seconds / 0.02) as usize {
            plant.step(&cmd, 0.02).unwrap();
            truths.push(*plant.truth());
        }
    }
    truths
}

#[test]
fn newton_follows_the_bracketed_trajectory_to_the_solvers_tolerance() {
    for (machine, pile) in [("r520s", "queens_limestone"), ("st14", "drift165_granite")] {
        let bracketed = script(machine, pile, PressureSolve::Bracketed);
        let newton = script(machine, pile, PressureSolve::Newton);
        let (mut pressure, mut extension, mut payload, mut x, mut differ) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0);
        for (b, n) in bracketed.iter().zip(&newton) {
            pressure = pressure.max((b.supply_pa - n.supply_pa).abs());
            extension =
                extension.max((b.boom_extension_m - n.boom_extension_m).abs()).max((b.bucket_extension_m - n.bucket_extension_m).abs());
            payload = payload.max((b.payload_kg - n.payload_kg).abs());
            x = x.max((b.machine_x_m - n.machine_x_m).abs());
            differ += usize::from(b.supply_pa.to_bits() != n.supply_pa.to_bits());
        }
        println!(
            "{machine}: |dp| {pressure:.3e} Pa, |dext| {extension:.3e} m, |dpayload| {payload:.3e} kg, |dx| {x:.3e} m, {differ} of {} pressures differ in bits",
            bracketed.len()
        );
        let last = bracketed.last().unwrap();
        assert!(last.payload_kg > 0.0 && last.boom_extension_m > 0.0, "{machine}: the script digs");
        assert!(differ > 10, "{machine}: the searches' pressures differ in bits at {differ} steps, so Newton's ran");
        assert!(pressure < 1.0, "{machine}: supply pressures {pressure} Pa apart");
        assert!(extension < 1e-7 && x < 1e-9, "{machine}: extensions {extension} m, positions {x} m apart");
        assert!(payload < 1e-6 * last.payload_kg, "{machine}: payloads {payload} kg apart");
    }
}
