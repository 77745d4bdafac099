//! What a picture of the plant needs, as plain data in one frame: the ground frame,
//! x along the ground (the same x as the machine's position), z up. The side view
//! is drawn from it elsewhere (the render crate); nothing here draws.

use nalgebra::Vector2;

use crate::pile::{Disc, Pile};
use crate::plant::Plant;

/// Points along the floor and the pile's surface in a view.
const PROFILE_POINTS: usize = 97;

/// The plant seen from the side, ground frame [m] and forces [N].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct View {
    /// Simulated time [s].
    pub time_s: f64,
    /// The floor, left to right [m].
    pub floor: Vec<[f64; 2]>,
    /// The pile's surface, left to right; empty for a pile of fragments [m].
    pub pile_surface: Vec<[f64; 2]>,
    /// The pile's fragments (ground frame) [m].
    pub fragments: Vec<Disc>,
    /// Pile toe along the ground [m].
    pub toe_x_m: f64,
    /// Front and rear axles on the floor [m].
    pub front_axle: [f64; 2],
    /// Rear axle [m].
    pub rear_axle: [f64; 2],
    /// Front axle to rear axle [m].
    pub wheelbase_m: f64,
    /// Boom pivot, bucket pivot, lip and heel [m].
    pub boom_pivot: [f64; 2],
    /// Bucket pivot [m].
    pub bucket_pivot: [f64; 2],
    /// Cutting lip [m].
    pub lip: [f64; 2],
    /// Heel of the bucket floor [m].
    pub heel: [f64; 2],
    /// Top of the bucket's back wall: the opening height above the heel, square to
    /// the bucket floor [m].
    pub back_top: [f64; 2],
    /// Bucket pivot to boom pivot length [m].
    pub boom_length_m: f64,
    /// Bulk volume in the bucket over its heaped capacity [-].
    pub fill: f64,
    /// The pile's reaction on the bucket at the lip: horizontal (positive pushes the
    /// bucket back) and the floor's upward reaction [N].
    pub reaction_n: [f64; 2],
    /// The machine's weight, to scale forces by [N].
    pub weight_n: f64,
    /// True while the lip is in the pile.
    pub in_pile: bool,
}

impl Plant {
    /// The plant as a picture needs it now.
    pub fn view(&self) -> View {
        let m = &self.params.machine;
        let s = &self.state;
        let frame = s.frame(m);
        let to_ground = |p: Vector2<f64>| [frame.front_x + p.x, frame.front_z + frame.slope * p.x + p.y];
        let ground = &s.ground;
        let wheelbase = m.body.wheelbase_m;
        let reach = wheelbase + m.linkage.boom_length_m;
        let (x0, x1) = (ground.toe_x - 3.0 * reach, ground.toe_x + 2.0 * reach);
        let xs = (0..PROFILE_POINTS).map(|k| x0 + (x1 - x0) * k as f64 / (PROFILE_POINTS - 1) as f64);
        let floor: Vec<[f64; 2]> = xs.clone().map(|x| [x, ground.floor_at(x) + ground.spill_at(x)]).collect();
        // Empty for a pile without a continuum surface.
        let pile_surface: Vec<[f64; 2]> = xs
            .filter(|&x| x >= ground.toe_x)
            .map_while(|x| Some([x, ground.floor_at(x) + self.pile.surface_height_m(x - ground.toe_x)?]))
            .collect();
        let mut fragments = Vec::new();
        self.pile.fragment_discs(&mut fragments);
        for d in &mut fragments {
            d.x_m += ground.toe_x;
            d.z_m += ground.floor_at(d.x_m);
        }
        let t = &s.truth;
        let mass = m.body.mass_kg + m.body.boom_mass_kg + m.body.bucket_mass_kg;
        View {
            time_s: s.time,
            floor,
            pile_surface,
            fragments,
            toe_x_m: ground.toe_x,
            front_axle: [frame.front_x, frame.front_z],
            rear_axle: [frame.front_x - wheelbase, frame.front_z - frame.slope * wheelbase],
            wheelbase_m: wheelbase,
            boom_pivot: to_ground(m.linkage.boom_pivot()),
            bucket_pivot: to_ground(s.pose.bucket_pivot),
            lip: to_ground(s.pose.lip),
            heel: to_ground(s.pose.heel),
            back_top: to_ground(s.pose.heel + Vector2::new(-s.pose.floor_dir.y, s.pose.floor_dir.x) * m.bucket.opening_height_m),
            boom_length_m: m.linkage.boom_length_m,
            fill: t.payload_m3 / m.bucket.heaped_volume_m3,
            reaction_n: [t.pile_force_n, t.floor_force_n],
            weight_n: mass * 9.81,
            in_pile: t.in_pile,
        }
    }
}
