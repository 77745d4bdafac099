//! Parameters of the multiscale pile: how its material splits between the continuum
//! (the fines and small fragments, a height field) and the rigid fragments (the
//! coarse surface layer and the oversize boulders, rapier3d bodies or spheres), and how the
//! continuum flows. The rapier world itself is stepped with the plant's `RockParams`
//! (physics step, substeps, rock friction, sleeping, freezing). Every field in SI
//! units or dimensionless, with its default and why.

use serde::{Deserialize, Serialize};

use crate::check;
use crate::error::ParamError;
use crate::pile::rocks::RockParams;
use crate::pile::spheres::SolverParams;

/// What simulates a multiscale pile's coarse layer (`coarse_solver = "rapier"` or
/// `"spheres"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CoarseSolver {
    /// rapier3d: the rock pile's convex hulls, resting on the continuum's tiled
    /// surface on balls at their vertices.
    #[default]
    Rapier,
    /// The plant's sphere solver (`pile::spheres`): each fragment a sphere of its
    /// equivalent diameter, rolling resistance standing in for its angularity,
    /// resting on the continuum's own grid as a one-sided height field.
    Spheres,
}

impl CoarseSolver {
    /// Every solver's config name.
    pub const NAMES: [&'static str; 2] = ["rapier", "spheres"];

    /// The config name.
    pub fn name(self) -> &'static str {
        match self {
            CoarseSolver::Rapier => "rapier",
            CoarseSolver::Spheres => "spheres",
        }
    }

    /// The solver of a config name.
    pub fn from_name(name: &str) -> Option<Self> {
        [CoarseSolver::Rapier, CoarseSolver::Spheres].into_iter().find(|s| s.name() == name)
    }
}

/// How a multiscale pile is built and how its continuum behaves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MultiscaleParams {
    /// Continuum cells across the bucket's width [-]: the cell side is the bucket's
    /// width over this. 24: 0.12 m cells for the ST14, 0.05 m for the R520S, a few
    /// cells per fragment of the coarse layer.
    pub cells_across_bucket: f64,
    /// Thickness of the coarse layer of rigid fragments on the pile's surface, in mean
    /// fragment sizes [-]. Dumped and blasted muck segregates: the coarse fragments roll
    /// to the surface and the toe, the fines stay in the core. 1: one layer of the
    /// preset's fragment sizes (photographic fragmentation measurements see the
    /// surface), bedded on the fines; thicker layers slide down a face at the
    /// preset's angle (rock on rock is less steep than rock bedded in fines).
    pub layer_sizes: f64,
    /// Porosity of the coarse layer, used to count its fragments [-]. 0.6: what the
    /// rigid-fragment pile's pours of these hulls measure (0.55-0.64).
    pub layer_porosity: f64,
    /// Factor on the preset's fragment sizes (mean and sd) for the layer's fragments
    /// [-]: 1 keeps the field's sizes; below 1 resolves the layer in more, smaller
    /// bodies (the benchmark uses it to run the dig with over 1,000 bodies).
    pub body_size_scale: f64,
    /// Friction of a fragment on the continuum's surface [-]: a fragment bedded into
    /// fines, which conform around it, grips more than rock on rock. 1.2: the least of
    /// 0.9, 1.0 and 1.2 at which the coarse layer stands still on both presets' faces
    /// (at 0.9 a few ST14 fragments slid 0.2-0.3 m within 3 s; at 1.0 the R520S's crept;
    /// measured on the two-sided surface, before the resettling at reset).
    pub surface_friction: f64,
    /// Angle of repose of the continuum above the pile's face angle [rad]: the face
    /// as built is stable; a cut's walls and the face ahead of the lip steeper than
    /// the face angle plus this flow. Estimate: 0.05 (3 deg).
    pub repose_margin_rad: f64,
    /// Spacing of the surface the fragments rest on, in mean fragment sizes [-]: the
    /// continuum's height field sampled every so many cells (at least every cell). A
    /// fragment then touches a few triangles rather than dozens. 0.5.
    pub surface_spacing_sizes: f64,
    /// Side of the square tiles that surface is built from [m]: a tile is rebuilt only
    /// when the continuum under it changed, and rapier keeps a resting fragment's
    /// contacts (skips their recomputation) only while the pair's relative rotation
    /// times the colliders' extents stays under 5 cm, which small tiles allow and a
    /// whole pile's height field does not. 1 m: a few fragments of the ST14's coarse
    /// layer (0.5-0.8 m), a bucket's width across the R520S's.
    pub surface_tile_m: f64,
    /// Longest time the surface the fragments rest on lags the continuum [s]: it is
    /// rebuilt at most this often while the continuum changes (rebuilding resets the
    /// contacts of every fragment on it). 0.05: the bucket moves 2-3 cm meanwhile.
    pub surface_update_s: f64,
    /// Longest time the coarse layer resettles at reset [s]. An episode gives each
    /// fragment its own density and friction, so the poured layer, at rest under the
    /// family's, adjusts: it resettles for `RockParams::resettle_s`, then on in steps
    /// of 0.1 s while any fragment moves faster than `resettle_speed_mps`, up to this.
    /// 4: measured over seeds 1-10 with the machine parked, after 0.3 s a few
    /// fragments on the faces slid and rolled on for 1-2 s (up to 0.4 m on the ST14,
    /// 0.56 m on the R520S); with the stop below and this cap no ST14 fragment moved
    /// in the 3 s after and no R520S one over 0.06 m (the ST14 stopped after 0.5-2 s,
    /// the R520S mostly took the 4 s: one small fragment wedged on its face can wobble
    /// in place at a few cm/s).
    pub resettle_max_s: f64,
    /// Speed under which every fragment must be to end the resettling early [m/s].
    /// 0.003: at 0.01 a few R520S fragments crept on by 1-2 cm.
    pub resettle_speed_mps: f64,
    /// Relaxation sweeps of the continuum per plant step around the bucket [-].
    pub relax_sweeps: usize,
    /// Rate at which material above the angle of repose flows [1/s]: each sweep moves
    /// this times the plant step of a neighbour pair's excess height (at most 0.4).
    /// 80: 0.4 a sweep at the ST14's 5 ms step, a collapse front crossing a 0.12 m cell
    /// per sweep. (Measured: 20 and 5 left the ST14 Case 3 digs as slow, 40 and 20 %
    /// successful against 40 % at 80: the flow is not what limits them.)
    pub flow_rate_per_s: f64,
    /// What simulates the coarse layer. Default `rapier` (the calibrated layer).
    pub coarse_solver: CoarseSolver,
    /// Rolling resistance of the coarse layer's spheres (`coarse_solver = "spheres"`)
    /// [-]: the resisting moment is at most this times the rolling radius times the
    /// normal force. 0.9: a layer of spheres on a 37-40 degree face (the presets')
    /// rolls down at 0.3 and 0.6 and holds at 0.9 (`plant/tests/spheres.rs`).
    pub sphere_rolling_resistance: f64,
}

impl Default for MultiscaleParams {
    fn default() -> Self {
        MultiscaleParams {
            cells_across_bucket: 24.0,
            layer_sizes: 1.0,
            layer_porosity: 0.6,
            body_size_scale: 1.0,
            surface_friction: 1.2,
            repose_margin_rad: 0.05,
            surface_spacing_sizes: 0.5,
            surface_tile_m: 1.0,
            surface_update_s: 0.05,
            resettle_max_s: 4.0,
            resettle_speed_mps: 0.003,
            relax_sweeps: 1,
            flow_rate_per_s: 80.0,
            coarse_solver: CoarseSolver::Rapier,
            sphere_rolling_resistance: 0.9,
        }
    }
}

impl MultiscaleParams {
    /// The sphere solver's settings for a layer stepped at `rocks`' physics step and
    /// substeps (`coarse_solver = "spheres"`).
    pub fn sphere_solver(&self, rocks: &RockParams) -> SolverParams {
        SolverParams {
            dt_s: rocks.physics_dt_s,
            substeps: rocks.substeps,
            rolling_resistance: self.sphere_rolling_resistance,
            ..SolverParams::default()
        }
    }

    /// Checks that the sphere solver can step at `rocks`' physics step and substeps:
    /// its soft contacts need two substeps a period (`SolverParams::contact_hz`).
    pub fn validate_with(&self, rocks: &RockParams) -> Result<(), ParamError> {
        if self.coarse_solver != CoarseSolver::Spheres {
            return Ok(());
        }
        let solver = self.sphere_solver(rocks);
        let most = rocks.substeps as f64 / (2.0 * solver.contact_hz);
        if rocks.physics_dt_s > most {
            return Err(ParamError {
                field: "rocks.physics_dt_s".into(),
                value: rocks.physics_dt_s.to_string(),
                allowed: format!(
                    "at most {most} s at {} substeps with multiscale.coarse_solver = \"spheres\" (its {} Hz contacts need two substeps a period)",
                    rocks.substeps, solver.contact_hz
                ),
            });
        }
        solver.validate("multiscale (the sphere solver)")
    }

    /// Checks every field; `prefix` is the dotted path (e.g. `multiscale`).
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let p = |f: &str| check::path(prefix, f);
        check::range(&p("cells_across_bucket"), self.cells_across_bucket, 4.0, 64.0)?;
        check::range(&p("layer_sizes"), self.layer_sizes, 0.5, 6.0)?;
        check::range(&p("layer_porosity"), self.layer_porosity, 0.2, 0.7)?;
        check::range(&p("body_size_scale"), self.body_size_scale, 0.3, 2.0)?;
        check::range(&p("surface_friction"), self.surface_friction, 0.0, 1.5)?;
        check::range(&p("repose_margin_rad"), self.repose_margin_rad, 0.0, 0.3)?;
        check::range(&p("surface_spacing_sizes"), self.surface_spacing_sizes, 0.0, 4.0)?;
        check::range(&p("surface_tile_m"), self.surface_tile_m, 0.1, 100.0)?;
        check::range(&p("surface_update_s"), self.surface_update_s, 0.0, 1.0)?;
        check::range(&p("resettle_max_s"), self.resettle_max_s, 0.0, 20.0)?;
        check::range(&p("resettle_speed_mps"), self.resettle_speed_mps, 0.0, 1.0)?;
        check::range(&p("relax_sweeps"), self.relax_sweeps as f64, 0.0, 16.0)?;
        check::range(&p("flow_rate_per_s"), self.flow_rate_per_s, 0.0, 1000.0)?;
        check::range(&p("sphere_rolling_resistance"), self.sphere_rolling_resistance, 0.0, 10.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_resettle_out_of_range_is_refused_naming_the_field_and_its_range() {
        assert!(MultiscaleParams::default().validate("multiscale").is_ok());
        let e = MultiscaleParams { resettle_max_s: -1.0, ..Default::default() }.validate("multiscale").unwrap_err().to_string();
        assert!(e.contains("multiscale.resettle_max_s") && e.contains("20"), "{e}");
        let e = MultiscaleParams { resettle_speed_mps: f64::NAN, ..Default::default() }.validate("multiscale").unwrap_err().to_string();
        assert!(e.contains("multiscale.resettle_speed_mps"), "{e}");
    }
}
