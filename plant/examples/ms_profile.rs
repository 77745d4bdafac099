//! Temporary: the built pile's profile, both solvers.
use loader_gym_plant::pile::CoarseSolver;
use loader_gym_plant::{PileModel, Plant, PlantParams, machine_preset, pile_preset};
fn main() {
    for solver in [CoarseSolver::Rapier, CoarseSolver::Spheres] {
        let mut p = PlantParams::new(machine_preset("st14").unwrap(), pile_preset("drift165_granite").unwrap());
        p.pile_model = PileModel::Multiscale;
        p.rocks.families = 1;
        p.pile.oversize_mean_count = 4.0;
        p.multiscale.coarse_solver = solver;
        let plant = Plant::new(p.clone(), 1).unwrap();
        let ms = plant.pile().multiscale().unwrap();
        let pos = ms.fragment_positions();
        println!("{solver:?}: {} fragments, height {:.2} face {:.1} deg", pos.len(), ms.built().height_m, ms.built().face_slope.atan().to_degrees());
        for k in 0..14 {
            let (x0, x1) = (-1.0 + 0.4 * k as f64, -0.6 + 0.4 * k as f64);
            let zs: Vec<f64> = pos.iter().filter(|q| q[0] >= x0 && q[0] < x1 && q[1].abs() < 1.5).map(|q| q[2]).collect();
            let top = zs.iter().cloned().fold(f64::NAN, f64::max);
            println!("  x {x0:5.1}..{x1:5.1}: {:3} centres, top {top:.2}, continuum {:.2}", zs.len(), ms.continuum().height_at(0.5 * (x0 + x1), 0.0));
        }
    }
}
