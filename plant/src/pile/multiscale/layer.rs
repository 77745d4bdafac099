//! The multiscale pile's coarse layer, whichever solver simulates it
//! (`MultiscaleParams::coarse_solver`): what the pile asks of it each step (the
//! bucket driven onto the hydraulic model's pose, the reaction measured, the
//! fragments it holds) and at each reset (the episode's densities and friction).

use nalgebra::Vector2;

use super::continuum::Continuum;
use super::layer_io::{Episode, LayerStep};
use super::rapier_layer::RapierLayer;
use super::sphere_layer::SphereLayer;
use crate::pile::Disc;
use crate::pile::rocks::bucket::BucketShape;

/// The coarse layer and its bucket.
#[derive(Debug, Clone)]
pub enum Layer {
    /// Convex hulls in rapier3d.
    Rapier(Box<RapierLayer>),
    /// Spheres in the plant's own solver.
    Spheres(Box<SphereLayer>),
}

macro_rules! each {
    ($self:expr, $l:ident => $e:expr) => {
        match $self {
            Layer::Rapier($l) => $e,
            Layer::Spheres($l) => $e,
        }
    };
}

impl Layer {
    /// Each fragment's centre [m], size [m] and mass [kg].
    pub fn fragments(&self) -> Vec<([f64; 3], f64, f64)> {
        each!(self, l => l.fragments())
    }

    /// Number of fragments.
    pub fn fragment_count(&self) -> usize {
        each!(self, l => l.fragment_count())
    }

    /// Fragments that move now (awake, not frozen).
    pub fn awake_fragments(&self) -> usize {
        each!(self, l => l.awake_fragments())
    }

    /// Largest fragment speed [m/s].
    pub fn max_fragment_speed(&self) -> f64 {
        each!(self, l => l.max_fragment_speed())
    }

    /// Position of the fastest fragment [m].
    pub fn fastest_fragment(&self) -> [f64; 3] {
        each!(self, l => l.fastest_fragment())
    }

    /// Centres of the fragments (only the oversize ones if `oversize_only`) [m].
    pub fn positions(&self, oversize_only: bool) -> Vec<[f64; 3]> {
        each!(self, l => l.positions(oversize_only))
    }

    /// Every fragment as a disc in the pile's x-z plane.
    pub fn discs(&self, out: &mut Vec<Disc>) {
        each!(self, l => l.discs(out))
    }

    /// Advances `seconds` in steps of `dt_s` with the bucket where it is.
    pub fn settle(&mut self, dt_s: f64, seconds: f64) {
        each!(self, l => l.settle(dt_s, seconds))
    }

    /// Brings the surface the fragments rest on up to the continuum's.
    pub fn update_surface(&mut self, continuum: &Continuum) {
        each!(self, l => l.update_surface(continuum))
    }

    /// Gives the fragments the episode's densities and friction and parks the bucket
    /// (of `shape`, its friction the episode's) at `park` in the pile's x-z plane [m].
    pub fn prepare(&mut self, episode: &mut Episode, shape: &BucketShape, park: Vector2<f64>) {
        each!(self, l => l.prepare(episode, shape, park))
    }

    /// Puts the bucket at the lip `lip` with its floor along `floor_dir`.
    pub fn place(&mut self, lip: Vector2<f64>, floor_dir: Vector2<f64>) {
        each!(self, l => l.place(lip, floor_dir))
    }

    /// One physics step of `dt_s` with the bucket driven onto the lip `lip`, its floor
    /// along `floor_dir`; None before the bucket is in the world.
    pub fn step(&mut self, lip: Vector2<f64>, floor_dir: Vector2<f64>, shape: &BucketShape, dt_s: f64) -> Option<LayerStep> {
        each!(self, l => l.step(lip, floor_dir, shape, dt_s))
    }
}
