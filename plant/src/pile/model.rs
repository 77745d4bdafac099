//! Which pile model a plant digs: the reduced-order pile (fast, laws), the
//! rigid-fragment pile (rapier3d, measured reactions) or the multiscale pile (a
//! continuum with laws and rigid fragments measured), chosen per plant by
//! `PlantParams::pile_model`.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::{Capture, Disc, Engagement, FloorParams, MultiscalePile, Pile, ReducedPile, RockPile, Sweep};
use crate::variation::Variation;

/// The pile model, as named in configs (`pile_model = "reduced"`, `"rocks"` or
/// `"multiscale"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PileModel {
    /// Reduced-order pile: FEE-shaped resistance laws.
    #[default]
    Reduced,
    /// Rigid fragments in rapier3d.
    Rocks,
    /// A continuum of fines (height field, laws) with a coarse layer and oversize
    /// boulders as rigid fragments in rapier3d.
    Multiscale,
}

impl PileModel {
    /// Every model's config name.
    pub const NAMES: [&'static str; 3] = ["reduced", "rocks", "multiscale"];

    /// The config name.
    pub fn name(self) -> &'static str {
        match self {
            PileModel::Reduced => "reduced",
            PileModel::Rocks => "rocks",
            PileModel::Multiscale => "multiscale",
        }
    }

    /// The model for a config name.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "reduced" => Some(PileModel::Reduced),
            "rocks" => Some(PileModel::Rocks),
            "multiscale" => Some(PileModel::Multiscale),
            _ => None,
        }
    }
}

/// Either pile, so one plant type serves both models. The reduced pile stays inline:
/// it is the fast path, stepped millions of times a second, and should not pay an
/// indirection; the rock pile's world is boxed.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)]
pub enum AnyPile {
    /// The reduced-order pile.
    Reduced(ReducedPile),
    /// The rigid-fragment pile (boxed: its world is large).
    Rocks(Box<RockPile>),
    /// The multiscale pile (boxed: its world is large).
    Multiscale(Box<MultiscalePile>),
}

impl AnyPile {
    /// The rock pile, when this is one.
    pub fn rocks(&self) -> Option<&RockPile> {
        match self {
            AnyPile::Rocks(r) => Some(r),
            _ => None,
        }
    }

    /// The multiscale pile, when this is one.
    pub fn multiscale(&self) -> Option<&MultiscalePile> {
        match self {
            AnyPile::Multiscale(m) => Some(m),
            _ => None,
        }
    }

    /// The rock pile, mutably, when this is one.
    pub fn rocks_mut(&mut self) -> Option<&mut RockPile> {
        match self {
            AnyPile::Rocks(r) => Some(r),
            _ => None,
        }
    }
}

macro_rules! each {
    ($self:ident, $p:ident => $e:expr) => {
        match $self {
            AnyPile::Reduced($p) => $e,
            AnyPile::Rocks($p) => $e,
            AnyPile::Multiscale($p) => $e,
        }
    };
}

impl Pile for AnyPile {
    fn reset(&mut self, seed: u64, sample_volume_m3: f64, variation: &Variation) {
        each!(self, p => p.reset(seed, sample_volume_m3, variation))
    }
    #[inline]
    fn engagement(&self, lip: Vector2<f64>, width_m: f64) -> Engagement {
        each!(self, p => p.engagement(lip, width_m))
    }
    #[inline]
    fn capture(&mut self, sweep: &Sweep) -> Capture {
        each!(self, p => p.capture(sweep))
    }
    fn bulk_density(&self) -> f64 {
        each!(self, p => p.bulk_density())
    }
    #[inline]
    fn floor(&self) -> &FloorParams {
        each!(self, p => p.floor())
    }
    #[inline]
    fn settled(&self) -> bool {
        each!(self, p => p.settled())
    }
    #[inline]
    fn simulates_contents(&self) -> bool {
        each!(self, p => p.simulates_contents())
    }
    #[inline]
    fn simulated_contents_kg(&self) -> f64 {
        each!(self, p => p.simulated_contents_kg())
    }
    #[inline]
    fn has_bodies(&self) -> bool {
        each!(self, p => p.has_bodies())
    }
    fn surface_height_m(&self, x: f64) -> Option<f64> {
        each!(self, p => p.surface_height_m(x))
    }
    fn fragment_discs(&self, out: &mut Vec<Disc>) {
        each!(self, p => p.fragment_discs(out))
    }
}
