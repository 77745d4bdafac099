//! Piles: what the bucket digs. One interface, `Pile`, so the fast reduced-order pile
//! and the rigid-fragment pile (rapier3d) stand behind the same plant.

mod model;
mod params;
mod presets;
mod reduced;
pub mod rocks;

pub use model::{AnyPile, PileModel};
pub use params::{FloorParams, PileParams};
pub use presets::{PILE_PRESETS, pile_preset};
pub use reduced::ReducedPile;
pub use rocks::{RockParams, RockPile};

use nalgebra::Vector2;

/// The pile's resistance to the bucket at one instant, as laws the machine's
/// stick-slip solvers can use: a static (Coulomb) part and a rate part.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Engagement {
    /// True when the lip is inside the pile.
    pub in_pile: bool,
    /// Height of material above the lip [m].
    pub depth_m: f64,
    /// Horizontal distance of the lip past the pile face at the lip's height [m].
    pub penetration_m: f64,
    /// Static resistance to forward motion of the bucket [N].
    pub penetration_resistance_n: f64,
    /// Rate resistance to forward motion [N s/m].
    pub penetration_damping: f64,
    /// Greatest resistance at the lip to curling through the material [N]; the
    /// plant mobilises it with the lip's travel (Dahl model).
    pub curl_resistance_n: f64,
    /// Rate resistance at the lip to curling [N s/m].
    pub curl_damping: f64,
    /// Friction coefficient of rock on the bucket's steel [-]: the pile's reaction to
    /// penetration has a downward component `tool_friction * penetration force`.
    pub tool_friction: f64,
    /// True when the lip presses on an oversize fragment.
    pub oversize: bool,
    /// A simulated pile's measured reaction on the bucket. When present the plant
    /// uses it instead of the resistance laws above (which are then zero).
    pub measured: Option<Wrench>,
}

/// The reaction of a simulated pile on the bucket, pile frame (x into the pile, z up).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wrench {
    /// Force on the bucket [N].
    pub force: Vector2<f64>,
    /// Moment on the bucket about the lip, positive from x towards z [N m].
    pub moment_at_lip: f64,
}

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
    /// Arc length the lip travelled by curling back during the step (>= 0) [m].
    pub curl_arc_m: f64,
    /// Cutting width [m].
    pub width_m: f64,
    /// Opening height of the bucket [m].
    pub opening_height_m: f64,
    /// Room left in the bucket [m^3].
    pub room_m3: f64,
}

/// Per-episode scaling of a pile's parameters, for domain randomisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PileVariation {
    /// Multiplies every resistance of the pile [-].
    pub resistance_scale: f64,
    /// Multiplies the rock density [-].
    pub density_scale: f64,
}

impl Default for PileVariation {
    fn default() -> Self {
        PileVariation { resistance_scale: 1.0, density_scale: 1.0 }
    }
}

/// A pile the plant can dig. Frame: x along the ground from the pile's toe into the
/// pile, z up from the floor. Implementors keep their parameters apart from their
/// state, and `reset` rebuilds the state from the parameters and a seed.
pub trait Pile {
    /// Draws a fresh pile for an episode. `sample_volume_m3` is the volume over which
    /// rock density averages (the bucket's heaped volume); `variation` scales the
    /// pile's parameters for this episode.
    fn reset(&mut self, seed: u64, sample_volume_m3: f64, variation: &PileVariation);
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
}
