//! The ground of one episode: the floor's height along the path, the material rolled
//! off the face onto the floor in front of the toe (spill), where the toe actually
//! is, and how stiff the floor is under the bucket.
//!
//! Ground frame: x along the ground with the nominal toe at 0, heights from the
//! nominal floor. The machine's frame stands on the floor under its front and rear
//! wheels; the floor under the bucket is measured from that line, so a bump under
//! the lip, a dip under the front wheels or spill at the toe all lower the lip's
//! clearance. The floor's height is a smooth profile through independent normal
//! heights spaced `roughness_length_m` apart (smoothstep between them); the spill is
//! a wedge, thickest at the toe, exponentially distributed in thickness between
//! episodes. The rock pile has its own floor in its world, so it gets a flat ground.

use crate::math;
use crate::pile::{FloorParams, PileParams};
use crate::rng::Rng;
use crate::streams;
use crate::variation::Variation;

/// Profile heights per episode [-].
const NODES: usize = 48;

/// The ground of one episode.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Ground {
    heights: [f64; NODES],
    /// 1 / the profile's spacing [1/m].
    inv_spacing: f64,
    first: f64,
    /// Ground x of the toe: the pile frame's origin [m].
    pub toe_x: f64,
    spill_m: f64,
    spill_length_m: f64,
    /// Bearing pressure the spill carries [Pa].
    pub spill_bearing_pa: f64,
    /// The floor's stiffness under the bucket this episode [N/m].
    pub stiffness_n_per_m: f64,
}

/// The line the machine's wheels stand on: the frame's height and slope.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Frame {
    /// Ground x of the front axle [m].
    pub front_x: f64,
    /// Floor height under the front wheels [m].
    pub front_z: f64,
    /// Slope of the line from the rear to the front wheels [-].
    pub slope: f64,
}

impl Ground {
    /// A flat ground with the toe where it is aimed and no spill.
    pub fn flat(floor: &FloorParams) -> Self {
        Ground {
            heights: [0.0; NODES],
            inv_spacing: 1.0,
            first: 0.0,
            toe_x: 0.0,
            spill_m: 0.0,
            spill_length_m: 1.0,
            spill_bearing_pa: 0.0,
            stiffness_n_per_m: floor.stiffness_n_per_m,
        }
    }

    /// The ground of the episode from `seed`: profile and stiffness by the floor's
    /// spreads times `variation.floor`, toe by `variation.face`, spill by
    /// `variation.spillage`, each from its own stream.
    pub fn draw(floor: &FloorParams, pile: &PileParams, seed: u64, variation: &Variation) -> Self {
        let mut profile = Rng::stream(seed, streams::FLOOR_PROFILE);
        let sd = floor.roughness_sd_m * variation.floor;
        let mut heights = [0.0; NODES];
        for h in &mut heights {
            *h = sd * profile.normal();
        }
        let log_sd = floor.stiffness_log_sd * variation.floor;
        let stiffness = floor.stiffness_n_per_m * math::exp(log_sd * profile.normal() - 0.5 * log_sd * log_sd);
        let toe_x = pile.toe_sd_m * variation.face * Rng::stream(seed, streams::TOE_POSITION).normal();
        // Exponential thickness: -ln(U) with U in (0, 1].
        let spill_m = pile.spill_mean_m * variation.spillage * -math::ln(1.0 - Rng::stream(seed, streams::SPILLAGE).uniform());
        // The profile spans the path from well behind the start to beyond the pile's front.
        let spacing = floor.roughness_length_m;
        Ground {
            heights,
            inv_spacing: 1.0 / spacing,
            first: -0.75 * spacing * NODES as f64,
            toe_x,
            spill_m,
            spill_length_m: pile.spill_length_m,
            spill_bearing_pa: pile.spill_bearing_pa,
            stiffness_n_per_m: stiffness,
        }
    }

    /// Floor height at ground x [m].
    pub fn floor_at(&self, x: f64) -> f64 {
        let s = (x - self.first) * self.inv_spacing;
        // Also catches a NaN position: the profile's first height.
        if s.is_nan() || s <= 0.0 {
            return self.heights[0];
        }
        // `s as usize >= NODES - 1` exactly, without converting first: an unsigned
        // 64-bit conversion is a dozen instructions on x86-64, and this runs several
        // times a physics step.
        if s >= (NODES - 1) as f64 {
            return self.heights[NODES - 1];
        }
        // 0 < s < NODES - 1: its whole part fits a u32.
        let i = s as u32 as usize;
        let t = s - i as f64;
        let w = t * t * (3.0 - 2.0 * t);
        self.heights[i] + (self.heights[i + 1] - self.heights[i]) * w
    }

    /// Thickness of the spill lying on the floor at ground x [m].
    #[inline]
    pub fn spill_at(&self, x: f64) -> f64 {
        let before_toe = self.toe_x - x;
        if self.spill_m <= 0.0 || !(0.0..self.spill_length_m).contains(&before_toe) {
            0.0
        } else {
            self.spill_m * (1.0 - before_toe / self.spill_length_m)
        }
    }

    /// The wheels' line for a machine whose front axle is at ground x `front_x`.
    #[inline]
    pub fn frame(&self, front_x: f64, wheelbase_m: f64) -> Frame {
        let front_z = self.floor_at(front_x);
        let rear_z = self.floor_at(front_x - wheelbase_m);
        Frame { front_x, front_z, slope: (front_z - rear_z) / wheelbase_m }
    }

    /// The floor's height under the machine-frame point `local_x` ahead of the front
    /// axle, measured from the wheels' line [m].
    #[inline]
    pub fn relative(&self, frame: &Frame, local_x: f64) -> f64 {
        self.floor_at(frame.front_x + local_x) - (frame.front_z + frame.slope * local_x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pile_preset;

    #[test]
    fn a_flat_ground_is_flat_and_a_drawn_one_varies_smoothly_and_by_its_seed() {
        let p = pile_preset("drift165_granite").unwrap();
        let flat = Ground::flat(&p.floor);
        assert_eq!(flat.relative(&flat.frame(-3.0, 3.9), 4.0), 0.0);
        let nominal = Ground::draw(&p.floor, &p, 5, &Variation::NOMINAL);
        assert!((-5.0..5.0).contains(&nominal.toe_x) && nominal.toe_x == 0.0);
        assert!((0..100).all(|i| nominal.floor_at(-5.0 + 0.1 * i as f64) == 0.0 && nominal.spill_at(-0.05 * i as f64) == 0.0));
        assert_eq!(nominal.stiffness_n_per_m, p.floor.stiffness_n_per_m);
        let a = Ground::draw(&p.floor, &p, 5, &Variation::STUDY);
        let b = Ground::draw(&p.floor, &p, 6, &Variation::STUDY);
        assert_ne!(a, b);
        assert_eq!(a, Ground::draw(&p.floor, &p, 5, &Variation::STUDY));
        // Smooth: neighbouring centimetres differ by far less than the roughness.
        let steps: Vec<f64> =
            (0..400).map(|i| (a.floor_at(-2.0 + 0.01 * (i + 1) as f64) - a.floor_at(-2.0 + 0.01 * i as f64)).abs()).collect();
        assert!(steps.iter().all(|d| *d < 0.2 * p.floor.roughness_sd_m), "{steps:?}");
        // Heights spread by the roughness over many seeds.
        let hs: Vec<f64> = (0..400).map(|s| Ground::draw(&p.floor, &p, s, &Variation::STUDY).floor_at(0.3)).collect();
        let sd = (hs.iter().map(|h| h * h).sum::<f64>() / hs.len() as f64).sqrt();
        assert!((sd - p.floor.roughness_sd_m).abs() < 0.25 * p.floor.roughness_sd_m, "sd {sd}");
    }

    #[test]
    fn the_profile_is_read_as_with_the_unsigned_index_bit_for_bit() {
        // The lookup as it was written with `s as usize`, the reference.
        let reference = |g: &Ground, x: f64| {
            let s = (x - g.first) * g.inv_spacing;
            if s.is_nan() || s <= 0.0 {
                return g.heights[0];
            }
            let i = s as usize;
            if i >= NODES - 1 {
                return g.heights[NODES - 1];
            }
            let t = s - i as f64;
            g.heights[i] + (g.heights[i + 1] - g.heights[i]) * (t * t * (3.0 - 2.0 * t))
        };
        let p = pile_preset("queens_limestone").unwrap();
        let g = Ground::draw(&p.floor, &p, 3, &Variation::STUDY);
        let (first, last) = (g.first, g.first + (NODES - 1) as f64 / g.inv_spacing);
        // Across the profile, at its nodes, just inside and outside both ends, far off
        // and not a number.
        let mut xs: Vec<f64> = (0..=4000).map(|k| first - 1.0 + (last - first + 2.0) * k as f64 / 4000.0).collect();
        xs.extend((0..NODES).map(|i| first + i as f64 / g.inv_spacing));
        for end in [first, last] {
            xs.extend([end, end.next_up(), end.next_down(), end + 1e-9, end - 1e-9]);
        }
        xs.extend([f64::MAX, f64::MIN, f64::INFINITY, f64::NEG_INFINITY, f64::NAN, 1e300]);
        let beyond = xs.iter().filter(|&&x| x >= last).count();
        assert!(beyond > 50, "{beyond} positions at or past the last node");
        for x in xs {
            assert_eq!(g.floor_at(x).to_bits(), reference(&g, x).to_bits(), "x = {x}");
        }
    }

    #[test]
    fn spill_is_a_wedge_in_front_of_the_toe() {
        let p = pile_preset("queens_limestone").unwrap();
        let g = (0..100).map(|s| Ground::draw(&p.floor, &p, s, &Variation::STUDY)).find(|g| g.spill_m > 0.01).unwrap();
        assert_eq!(g.spill_at(g.toe_x + 0.01), 0.0, "none in the pile");
        assert!((g.spill_at(g.toe_x) - g.spill_m).abs() < 1e-12);
        assert!(g.spill_at(g.toe_x - 0.5 * p.spill_length_m) > 0.0);
        assert_eq!(g.spill_at(g.toe_x - 1.01 * p.spill_length_m), 0.0);
        let mean = (0..2000).map(|s| Ground::draw(&p.floor, &p, s, &Variation::STUDY).spill_m).sum::<f64>() / 2000.0;
        assert!((mean - p.spill_mean_m).abs() < 0.1 * p.spill_mean_m, "mean spill {mean}");
    }
}
