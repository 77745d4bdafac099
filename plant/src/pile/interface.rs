//! What a pile model offers the plant: the `Pile` trait, the bucket's sweep through
//! the material in one step, and what it captured.

use nalgebra::Vector2;

use super::{Engagement, FloorParams};
use crate::variation::Variation;

/// Material moved into the bucket during one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Capture {
    /// Bulk volume captured [m^3].
    pub volume_m3: f64,
    /// Mass captured [kg].
    pub mass_kg: f64,
}

/// The bucket's motion over one step, as the pile needs it to move material.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sweep {
    /// Lip position at the start of the step, pile frame [m].
    pub lip_from: Vector2<f64>,
    /// Lip position at the end of the step [m].
    pub lip_to: Vector2<f64>,
    /// Unit vector along the bucket floor towards the lip at the end of the step.
    pub floor_dir: Vector2<f64>,
    /// The same at the start of the step.
    pub floor_dir_from: Vector2<f64>,
    /// Arc length the lip travelled by curling back during the step (>= 0) [m].
    pub curl_arc_m: f64,
    /// Cutting width [m].
    pub width_m: f64,
    /// Opening height of the bucket [m].
    pub opening_height_m: f64,
    /// Room left in the bucket [m^3].
    pub room_m3: f64,
    /// Length of the step [s].
    pub dt_s: f64,
}

/// A pile the plant can dig. Frame: x along the ground from the pile's toe into the
/// pile, z up from the floor. Implementors keep their parameters apart from their
/// state, and `reset` rebuilds the state from the parameters and a seed.
pub trait Pile {
    /// Draws a fresh pile for an episode. `sample_volume_m3` is the volume over which
    /// rock density averages (the bucket's heaped volume); `variation` scales the
    /// pile's parameters and spreads for this episode.
    fn reset(&mut self, seed: u64, sample_volume_m3: f64, variation: &Variation);
    /// Resistance to a bucket with its lip at `lip` and cutting width `width_m`.
    fn engagement(&self, lip: Vector2<f64>, width_m: f64) -> Engagement;
    /// Moves material into the bucket as it sweeps.
    fn capture(&mut self, sweep: &Sweep) -> Capture;
    /// Bulk density of the material this episode [kg/m^3].
    fn bulk_density(&self) -> f64;
    /// The floor under the pile and the machine.
    fn floor(&self) -> &FloorParams;
    /// True when this episode's pile is settled (compacted), false when freshly disturbed.
    fn settled(&self) -> bool;
    /// True when the pile simulates what the bucket holds (its weight is in the
    /// measured reaction, and material leaves only by falling out); false when the
    /// plant adds the payload's weight and spills it by the bucket's capacity.
    fn simulates_contents(&self) -> bool {
        false
    }

    /// Mass of what the bucket holds whose weight is already in the measured reaction
    /// (fragments it simulates); the plant adds the weight of the rest [kg].
    fn simulated_contents_kg(&self) -> f64 {
        0.0
    }

    /// True when the pile simulates bodies on its own flat floor (the machine's floor
    /// is then that flat floor, not a drawn profile).
    fn has_bodies(&self) -> bool {
        self.simulates_contents()
    }
    /// Height of the pile's surface above the floor at pile x, for pictures; `None`
    /// for a pile with no continuum surface (its fragments are its picture) [m].
    fn surface_height_m(&self, _x: f64) -> Option<f64> {
        None
    }
    /// The pile's fragments as discs in the side view, for pictures (none for a pile
    /// without bodies).
    fn fragment_discs(&self, _out: &mut Vec<Disc>) {}
}

/// A fragment seen from the side: centre in the pile frame and equivalent radius.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disc {
    /// Centre along the ground from the toe [m].
    pub x_m: f64,
    /// Centre height above the floor [m].
    pub z_m: f64,
    /// Equivalent radius [m].
    pub radius_m: f64,
    /// True for an oversize fragment.
    pub oversize: bool,
}
