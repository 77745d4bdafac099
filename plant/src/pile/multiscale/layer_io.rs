//! What passes between the multiscale pile and its coarse layer, whichever solver
//! simulates it: the fragments placed to be poured, an episode's draw of their
//! properties, and what a physics step measured.

use rapier3d::prelude::Vector;

use crate::pile::Wrench;
use crate::rng::Rng;

/// A fragment placed to be poured: its centre [m], equivalent diameter [m], whether
/// it is oversize, and its shape.
pub struct Placed<F> {
    /// Centre [m].
    pub centre: Vector,
    /// Equivalent diameter [m].
    pub size_m: f64,
    /// True for the preset's oversize fragments.
    pub oversize: bool,
    /// Its shape.
    pub fragment: F,
}

/// What one physics step of the layer measured.
#[derive(Debug, Clone, Copy)]
pub struct LayerStep {
    /// The fragments' reaction on the bucket, about the lip.
    pub reaction: Wrench,
    /// True when an oversize fragment touches the bucket.
    pub oversize_contact: bool,
    /// Fragments in the bucket: count, true mass [kg] and solid volume [m^3].
    pub held: (usize, f64, f64),
}

/// An episode's draw of the fragments' properties.
pub struct Episode {
    /// The episode's random stream (one normal per fragment, in order).
    pub rng: Rng,
    /// Mean rock density [kg/m^3].
    pub density_kg_m3: f64,
    /// Spread of a fragment's density about the mean [kg/m^3].
    pub density_sd_kg_m3: f64,
    /// Factor on every density [-].
    pub density_scale: f64,
    /// Rock-on-rock friction [-].
    pub rock_friction: f64,
}

impl Episode {
    /// The next fragment's density, bounded to 0.4-1.6 of the mean [kg/m^3].
    pub fn density(&mut self) -> f64 {
        let rho = self.density_kg_m3;
        self.density_scale * (rho + self.density_sd_kg_m3 * self.rng.normal()).clamp(0.4 * rho, 1.6 * rho)
    }
}
