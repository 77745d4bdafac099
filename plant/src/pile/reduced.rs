//! The reduced-order pile: a wedge of fragmented rock with FEE-shaped resistance,
//! heterogeneity drawn from the episode's seed, and hidden oversize fragments.
//!
//! Geometry (pile frame): the face rises from the toe at x = 0 at `face_angle_rad`
//! to a flat top at `height_m`. The material above the lip, `h`, and the lip's
//! penetration past the face, `L`, set the resistance. Heterogeneity, all from the
//! seed: the episode's rock density (averaged over a bucketful of fragments), a
//! lognormal cohesion/stiffness factor, settled or disturbed packing, a fluctuation
//! along the lip's path with one fragment size as its correlation length, and up to
//! eight oversize fragments (mean + 2.5..4 sd in size) that concentrate force where
//! the lip meets them and add their solid mass when they are scooped up; with
//! `PileParams::jam`, fragments that jam the curl (`jam.rs`).

use std::sync::Arc;

use nalgebra::Vector2;

use super::{Capture, Coupling, Engagement, FloorParams, Jams, Pile, PileParams, ResistanceLaws, Sweep};
use crate::math;
use crate::rng::Rng;
use crate::streams;
use crate::variation::Variation;

const NOISE_NODES: usize = 64;
const MAX_OVERSIZE: usize = 8;
const G: f64 = 9.81;

#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Oversize {
    centre: Vector2<f64>,
    radius: f64,
    captured: bool,
}

/// Per-episode state of the reduced pile; parameters are shared and never change.
#[derive(Debug, Clone, PartialEq)]
pub struct ReducedPile {
    params: Arc<PileParams>,
    /// tan of this episode's face angle.
    face_slope: f64,
    /// Standard deviation of the log-resistance fluctuation this episode [-].
    fluctuation_sd: f64,
    rock_density: f64,
    bulk_density: f64,
    fragment_size: f64,
    factor: f64,
    settled: bool,
    noise: [f64; NOISE_NODES],
    oversize: [Oversize; MAX_OVERSIZE],
    oversize_count: usize,
    path_m: f64,
    jams: Jams,
}

impl ReducedPile {
    /// A pile for these parameters, drawn from `seed`.
    pub fn new(params: Arc<PileParams>, seed: u64, sample_volume_m3: f64) -> Self {
        let mut pile = ReducedPile {
            face_slope: math::tan(params.face_angle_rad),
            fluctuation_sd: params.fluctuation_log_sd,
            params,
            rock_density: 0.0,
            bulk_density: 0.0,
            fragment_size: 0.0,
            factor: 1.0,
            settled: true,
            noise: [0.0; NOISE_NODES],
            oversize: [Oversize::default(); MAX_OVERSIZE],
            oversize_count: 0,
            path_m: 0.0,
            jams: Jams::new(Rng::new(0)),
        };
        pile.reset(seed, sample_volume_m3, &Variation::default());
        pile
    }

    /// The parameters.
    pub fn params(&self) -> &PileParams {
        &self.params
    }

    /// Number of oversize fragments hidden in this episode's pile.
    pub fn oversize_count(&self) -> usize {
        self.oversize_count
    }

    #[inline]
    fn surface(&self, x: f64) -> f64 {
        (x * self.face_slope).clamp(0.0, self.params.height_m)
    }

    #[inline]
    fn fluctuation(&self) -> f64 {
        let s = self.path_m / self.fragment_size;
        let i = s.floor();
        let frac = s - i;
        let i = (i as usize) % NOISE_NODES;
        let n = self.noise[i] * (1.0 - frac) + self.noise[(i + 1) % NOISE_NODES] * frac;
        let sd = self.fluctuation_sd;
        math::exp(sd * n - 0.5 * sd * sd)
    }

    #[inline]
    fn oversize_factor(&self, lip: Vector2<f64>) -> (f64, bool) {
        let mut f = 1.0;
        let mut touching = false;
        for o in &self.oversize[..self.oversize_count] {
            if o.captured {
                continue;
            }
            let reach = 1.25 * o.radius;
            let d = (lip - o.centre).norm();
            if d < reach {
                f += self.params.oversize_force_factor * (1.0 - d / reach);
                touching = true;
            }
        }
        (f, touching)
    }

    /// The resistance laws for a lip at `lip` with `depth_m` of material above it and
    /// `penetration_m` past the face (the geometry is the caller's: this pile's wedge,
    /// or a multiscale pile's dug continuum); out of the material when either is
    /// not positive.
    #[inline]
    pub(crate) fn laws(&self, lip: Vector2<f64>, width_m: f64, depth: f64, penetration: f64) -> Engagement {
        let p = &*self.params;
        if depth <= 0.0 || penetration <= 0.0 {
            return Engagement { tool_friction: p.tool_friction, ..Default::default() };
        }
        let h = depth.min(p.height_m);
        let (oversize, touching) = self.oversize_factor(lip);
        let k = self.factor * self.fluctuation() * (1.0 + p.core_stiffening_per_m * penetration) * oversize;
        // FEE shape: weight term in h^2, cohesion term in h.
        let base = k * width_m * h * (self.bulk_density * G * h + 2.0 * p.cohesion_pa);
        let pen = p.penetration_factor * base;
        let jam = p.jam.as_ref().map_or(0.0, |j| self.jams.resistance_n(j));
        let curl = p.curl_factor * base;
        Engagement {
            in_pile: true,
            depth_m: depth,
            penetration_m: penetration,
            tool_friction: p.tool_friction,
            oversize: touching,
            coupling: Coupling::Laws(ResistanceLaws {
                penetration_resistance_n: pen,
                penetration_damping: pen / p.rate_reference_mps,
                curl_resistance_n: curl + jam,
                curl_damping: curl / p.rate_reference_mps,
            }),
        }
    }

    /// The lip's step `sweep` through the material (`inside`) or outside it: the path
    /// along which the resistance fluctuates and the jams sit, and the jams.
    pub(crate) fn advance(&mut self, sweep: &Sweep, inside: bool) {
        if inside {
            self.path_m += (sweep.lip_to - sweep.lip_from).norm() + sweep.curl_arc_m;
            if let Some(j) = &self.params.jam {
                self.jams.advance(j, self.path_m, sweep.curl_arc_m, sweep.dt_s, self.fragment_size);
            }
        } else if let Some(j) = &self.params.jam {
            self.jams.leave(j, self.path_m);
        }
    }
}

impl Pile for ReducedPile {
    fn reset(&mut self, seed: u64, sample_volume_m3: f64, variation: &Variation) {
        let p = self.params.clone();
        // Every spread of the pile scales with the episode's heterogeneity.
        let h = variation.heterogeneity;
        let mut rng = Rng::stream(seed, streams::REDUCED_PILE);
        // Density of a bucketful averages over its fragments: the sd shrinks as 1/sqrt(n).
        let fragment_volume = std::f64::consts::PI / 6.0 * p.fragment_size_m.powi(3);
        let n = (sample_volume_m3 * (1.0 - p.porosity) / fragment_volume).max(1.0);
        let density_sd = h * p.rock_density_sd_kg_m3 / n.sqrt();
        self.rock_density = variation.density_scale
            * (p.rock_density_kg_m3 + density_sd * rng.normal()).clamp(0.6 * p.rock_density_kg_m3, 1.4 * p.rock_density_kg_m3);
        let size_sd = h * p.fragment_size_sd_m / n.sqrt();
        self.fragment_size = (p.fragment_size_m + size_sd * rng.normal()).max(0.3 * p.fragment_size_m);
        // Without heterogeneity the pile is the settled one.
        let packed = rng.uniform();
        self.settled = h == 0.0 || packed < p.settled_probability;
        let packing = if self.settled { 1.0 } else { p.unsettled_density_factor };
        self.bulk_density = self.rock_density * (1.0 - p.porosity) * packing;
        let log_sd = h * p.cohesion_log_sd;
        let cohesion = math::exp(log_sd * rng.normal() - 0.5 * log_sd * log_sd);
        self.factor = variation.resistance_scale * cohesion * if self.settled { p.settled_factor } else { 1.0 };
        for v in &mut self.noise {
            *v = rng.normal();
        }
        self.fluctuation_sd = h * p.fluctuation_log_sd;
        // This episode's face, from its own stream.
        let face = p.face_angle_rad + variation.face * p.face_angle_sd_rad * Rng::stream(seed, streams::FACE_ANGLE).normal();
        self.face_slope = math::tan(face.clamp(0.1, 1.2));
        // Oversize fragments hide inside the part of the pile a bucket reaches.
        self.oversize_count = (rng.poisson(h * p.oversize_mean_count) as usize).min(MAX_OVERSIZE);
        let toe_to_top = p.height_m / self.face_slope;
        for o in &mut self.oversize[..self.oversize_count] {
            let size = p.fragment_size_m + rng.range(2.5, 4.0) * p.fragment_size_sd_m;
            let x = rng.range(0.15, 1.0) * toe_to_top;
            let z = rng.range(0.0, 0.8) * (x * self.face_slope).min(p.height_m);
            *o = Oversize { centre: Vector2::new(x, z), radius: 0.5 * size, captured: false };
        }
        self.path_m = 0.0;
        if let Some(j) = &p.jam {
            self.jams.reset(Rng::stream(seed, streams::JAMS), j);
        }
    }

    #[inline]
    fn engagement(&self, lip: Vector2<f64>, width_m: f64) -> Engagement {
        let depth = self.surface(lip.x) - lip.y;
        let face_x = lip.y.max(0.0) / self.face_slope;
        self.laws(lip, width_m, depth, lip.x - face_x)
    }
    #[inline]
    fn capture(&mut self, sweep: &Sweep) -> Capture {
        let lip = sweep.lip_to;
        let depth = self.surface(lip.x) - lip.y;
        let face_x = lip.y.max(0.0) / self.face_slope;
        if depth <= 0.0 || lip.x <= face_x {
            self.advance(sweep, false);
            return Capture::default();
        }
        self.advance(sweep, true);
        if sweep.room_m3 <= 0.0 {
            return Capture::default();
        }
        // Material above the lip, up to the opening, enters by the pile's intake rule
        // (`intake.rs`) as the lip advances and curls.
        let h_cap = depth.min(sweep.opening_height_m);
        let volume = self.params.intake.volume_m3(sweep, h_cap, self.params.fill_efficiency).min(sweep.room_m3);
        let mut mass = volume * self.bulk_density;
        // Oversize fragments in the captured band that fit the opening are scooped up.
        for o in &mut self.oversize[..self.oversize_count] {
            let above = o.centre.y - lip.y;
            if !o.captured
                && (o.centre.x - lip.x).abs() < o.radius
                && above > 0.0
                && above < h_cap
                && 2.0 * o.radius < sweep.opening_height_m
            {
                o.captured = true;
                let v = 4.0 / 3.0 * std::f64::consts::PI * o.radius.powi(3);
                mass += v * (self.rock_density - self.bulk_density);
            }
        }
        Capture { volume_m3: volume, mass_kg: mass }
    }

    fn bulk_density(&self) -> f64 {
        self.bulk_density
    }

    #[inline]
    fn floor(&self) -> &FloorParams {
        &self.params.floor
    }

    fn surface_height_m(&self, x: f64) -> Option<f64> {
        Some(self.surface(x))
    }

    fn settled(&self) -> bool {
        self.settled
    }
}
