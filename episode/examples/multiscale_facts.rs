//! The multiscale pile as built for each machine's study pile: fragments, height,
//! face, bulk density, and the time to build it (`SCALE=0.34` scales the layer's
//! fragments; `PROFILE=1` prints a side profile).
//! `cargo run --release -p loader-gym-episode --example multiscale_facts`
use loader_gym_episode::StudySetup;
use loader_gym_plant::pile::Pile;
use loader_gym_plant::{PileModel, Plant};

fn main() {
    for machine in ["st14", "r520s"] {
        let mut p = StudySetup::named(machine).unwrap().plant_params(PileModel::Multiscale);
        if let Ok(s) = std::env::var("SCALE") {
            p.multiscale.body_size_scale = s.parse().unwrap();
        }
        let t0 = std::time::Instant::now();
        let plant = Plant::new(p.clone(), 1).unwrap();
        let m = plant.pile().multiscale().unwrap();
        let b = m.built();
        println!(
            "{machine}: {} fragments (x{:.2}), height {:.2} m (preset {:.2}), face {:.1} deg (preset {:.1}), bulk density {:.0} kg/m3 (preset {:.0}), fragments {:.0} % of the mass, speed at rest {:.3} m/s at {:.2?}, built in {:.1} s",
            m.fragment_count(),
            b.coarse_grain,
            b.height_m,
            p.pile.height_m,
            b.face_slope.atan().to_degrees(),
            p.pile.face_angle_rad.to_degrees(),
            b.bulk_density_kg_m3,
            p.pile.rock_density_kg_m3 * (1.0 - p.pile.porosity),
            100.0 * b.body_mass_share,
            m.max_fragment_speed(),
            m.fastest_fragment(),
            t0.elapsed().as_secs_f64()
        );
        let buried = m.fragment_positions().iter().filter(|q| q[2] < m.continuum().height_at(q[0], q[1])).count();
        println!("  {buried} fragment centres below the continuum's surface");
        if std::env::var("PROFILE").is_ok() {
            profile(&plant);
        }
    }
}

/// Side profile of the built pile: per 0.5 m of x, the continuum's height on the
/// centre line, the highest fragment top and the number of fragments.
fn profile(plant: &Plant) {
    let m = plant.pile().multiscale().unwrap();
    let mut discs = Vec::new();
    m.fragment_discs(&mut discs);
    for i in -8..24 {
        let x = i as f64 * 0.5;
        let inb: Vec<_> = discs.iter().filter(|d| d.x_m >= x && d.x_m < x + 0.5).collect();
        let top = inb.iter().map(|d| d.z_m + d.radius_m).fold(0.0, f64::max);
        println!("  x {x:5.1}: continuum {:.2} top {:.2} n {}", m.continuum().height_at(x + 0.25, 0.0), top, inb.len());
    }
}
