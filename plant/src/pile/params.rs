//! Parameters of the reduced-order pile and of the floor under it.

use serde::{Deserialize, Serialize};

use super::{Intake, JamParams};
use crate::check;
use crate::error::ParamError;

/// The floor the machine drives on and the pile rests on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FloorParams {
    /// Peak tyre-floor friction coefficient [-].
    pub tyre_friction_peak: f64,
    /// Sliding tyre-floor friction coefficient once the wheels slip [-].
    pub tyre_friction_slide: f64,
    /// Rolling resistance coefficient [-].
    pub rolling_resistance: f64,
    /// Effective stiffness of the floor under the bucket, tyre compliance included [N/m].
    pub stiffness_n_per_m: f64,
    /// Friction coefficient of the bucket's steel on the floor [-].
    pub steel_friction: f64,
    /// Standard deviation of the floor's height along the path, measured from the line
    /// the machine's wheels stand on [m] (0: a flat floor).
    #[serde(default)]
    pub roughness_sd_m: f64,
    /// Distance over which the floor's height changes: the spacing of its profile's
    /// independent heights [m].
    #[serde(default = "default_roughness_length")]
    pub roughness_length_m: f64,
    /// Standard deviation of the log of the floor's stiffness between episodes (soft
    /// clay against rock) [-].
    #[serde(default)]
    pub stiffness_log_sd: f64,
}

fn default_roughness_length() -> f64 {
    1.0
}

fn default_spill_length() -> f64 {
    0.5
}

fn default_spill_bearing() -> f64 {
    3e5
}

fn default_elastic_modulus() -> f64 {
    5e6
}

/// A fragmented rock pile (muck pile) for the reduced-order model.
///
/// The resistance follows the shape of the Fundamental Earthmoving Equation:
/// `R = k * w * N * h * (rho_b g h + 2 c)`, with `w` the cutting width, `h` the
/// height of material above the lip, `rho_b` the bulk density, `c` the cohesion and
/// `N` a dimensionless factor for penetration or curl; `k` carries heterogeneity
/// (settled state, cohesion, fragment-scale fluctuation, core stiffening, oversize).
/// Resistance grows with speed as `1 + v / rate_reference_mps`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PileParams {
    /// Name of the pile.
    pub name: String,
    /// Mean rock density by water displacement [kg/m^3].
    pub rock_density_kg_m3: f64,
    /// Standard deviation of fragment density [kg/m^3].
    pub rock_density_sd_kg_m3: f64,
    /// Mean fragment size [m].
    pub fragment_size_m: f64,
    /// Standard deviation of fragment size [m].
    pub fragment_size_sd_m: f64,
    /// Void fraction of the settled pile [-]. Estimates in the presets: 0.3-0.35, muck piles of well-graded blasted rock.
    pub porosity: f64,
    /// Pile height [m].
    pub height_m: f64,
    /// Angle of the pile face to the floor [rad].
    pub face_angle_rad: f64,
    /// Dimensionless penetration resistance factor [-].
    pub penetration_factor: f64,
    /// Dimensionless curl resistance factor [-].
    pub curl_factor: f64,
    /// Apparent cohesion of the fines [Pa].
    pub cohesion_pa: f64,
    /// Standard deviation of the log of the episode's cohesion/stiffness factor [-].
    pub cohesion_log_sd: f64,
    /// Speed at which resistance doubles over its static value [m/s].
    pub rate_reference_mps: f64,
    /// Lip travel over which the material's resistance to curl mobilises (and
    /// unloads on a reversal) [m].
    pub curl_mobilisation_m: f64,
    /// Friction coefficient of rock on steel [-].
    pub tool_friction: f64,
    /// Relative increase of resistance per metre of penetration (fines and moisture in the core) [1/m].
    pub core_stiffening_per_m: f64,
    /// Fraction of bulk material in the lip's path that ends up in the bucket [-].
    pub fill_efficiency: f64,
    /// Probability that an episode's pile is settled rather than freshly disturbed [-].
    pub settled_probability: f64,
    /// Resistance multiplier of a settled pile over a disturbed one [-].
    pub settled_factor: f64,
    /// Bulk density multiplier of a disturbed pile (looser packing) [-].
    pub unsettled_density_factor: f64,
    /// Standard deviation of the log-resistance fluctuation along the lip's path,
    /// with a correlation length of one mean fragment size [-].
    pub fluctuation_log_sd: f64,
    /// Mean number of hidden oversize fragments in the dig zone [-].
    pub oversize_mean_count: f64,
    /// Resistance multiplier added at the centre of an oversize fragment [-].
    pub oversize_force_factor: f64,
    /// Standard deviation of the toe's position along the path between episodes [m].
    #[serde(default)]
    pub toe_sd_m: f64,
    /// Standard deviation of the face angle between episodes [rad].
    #[serde(default)]
    pub face_angle_sd_rad: f64,
    /// Mean thickness at the toe of the material rolled off the face onto the floor in
    /// the bucket's path before entry; exponentially distributed between episodes [m].
    #[serde(default)]
    pub spill_mean_m: f64,
    /// How far in front of the toe the spilled material reaches; it thins to nothing
    /// there [m].
    #[serde(default = "default_spill_length")]
    pub spill_length_m: f64,
    /// Bearing pressure the spilled material can carry under the bucket before it is
    /// pushed aside [Pa].
    #[serde(default = "default_spill_bearing")]
    pub spill_bearing_pa: f64,
    /// Resistance to curl at the lip per newton of the pile's reaction to penetration
    /// [-]: the machine's thrust confines the material the bucket curls through, so
    /// easing the thrust (neutral) lets a stalled bucket curl on.
    #[serde(default)]
    pub curl_confinement: f64,
    /// Elastic modulus of the muck in front of the bucket: with the tyres, how far the
    /// machine springs back off the pile when its thrust goes [Pa].
    #[serde(default = "default_elastic_modulus")]
    pub elastic_modulus_pa: f64,
    /// How material crosses the bucket's opening (`intake.rs`).
    #[serde(default, skip_serializing_if = "Intake::is_lip_arc")]
    pub intake: Intake,
    /// Fragments that jam the curl (none without).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jam: Option<JamParams>,
    /// The floor.
    pub floor: FloorParams,
}

impl PileParams {
    /// Bulk density of the settled pile at the mean rock density [kg/m^3].
    pub fn nominal_bulk_density(&self) -> f64 {
        self.rock_density_kg_m3 * (1.0 - self.porosity)
    }

    /// Checks every field; `prefix` is the dotted path (e.g. `pile`).
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let p = |f: &str| check::path(prefix, f);
        check::range(&p("rock_density_kg_m3"), self.rock_density_kg_m3, 500.0, 8000.0)?;
        check::range(&p("rock_density_sd_kg_m3"), self.rock_density_sd_kg_m3, 0.0, 3000.0)?;
        check::range(&p("fragment_size_m"), self.fragment_size_m, 0.001, 3.0)?;
        check::range(&p("fragment_size_sd_m"), self.fragment_size_sd_m, 0.0, 3.0)?;
        check::range(&p("porosity"), self.porosity, 0.05, 0.7)?;
        check::range(&p("height_m"), self.height_m, 0.1, 20.0)?;
        check::range(&p("face_angle_rad"), self.face_angle_rad, 0.1, 1.2)?;
        check::range(&p("penetration_factor"), self.penetration_factor, 0.0, 100.0)?;
        check::range(&p("curl_factor"), self.curl_factor, 0.0, 100.0)?;
        check::range(&p("cohesion_pa"), self.cohesion_pa, 0.0, 1e6)?;
        check::range(&p("cohesion_log_sd"), self.cohesion_log_sd, 0.0, 1.0)?;
        check::positive(&p("rate_reference_mps"), self.rate_reference_mps, 100.0)?;
        check::range(&p("curl_mobilisation_m"), self.curl_mobilisation_m, 0.001, 1.0)?;
        check::range(&p("tool_friction"), self.tool_friction, 0.0, 1.5)?;
        check::range(&p("core_stiffening_per_m"), self.core_stiffening_per_m, 0.0, 10.0)?;
        check::range(&p("fill_efficiency"), self.fill_efficiency, 0.0, 1.0)?;
        check::range(&p("settled_probability"), self.settled_probability, 0.0, 1.0)?;
        check::range(&p("settled_factor"), self.settled_factor, 0.5, 5.0)?;
        check::range(&p("unsettled_density_factor"), self.unsettled_density_factor, 0.5, 1.0)?;
        check::range(&p("fluctuation_log_sd"), self.fluctuation_log_sd, 0.0, 1.5)?;
        check::range(&p("oversize_mean_count"), self.oversize_mean_count, 0.0, 8.0)?;
        check::range(&p("oversize_force_factor"), self.oversize_force_factor, 0.0, 20.0)?;
        check::range(&p("toe_sd_m"), self.toe_sd_m, 0.0, 2.0)?;
        check::range(&p("face_angle_sd_rad"), self.face_angle_sd_rad, 0.0, 0.3)?;
        check::range(&p("spill_mean_m"), self.spill_mean_m, 0.0, 1.0)?;
        check::positive(&p("spill_length_m"), self.spill_length_m, 5.0)?;
        check::positive(&p("spill_bearing_pa"), self.spill_bearing_pa, 1e8)?;
        check::range(&p("elastic_modulus_pa"), self.elastic_modulus_pa, 1e5, 1e10)?;
        check::range(&p("curl_confinement"), self.curl_confinement, 0.0, 5.0)?;
        if let Some(j) = &self.jam {
            j.validate(&p("jam"))?;
        }
        let f = |n: &str| check::path(&p("floor"), n);
        check::range(&f("tyre_friction_peak"), self.floor.tyre_friction_peak, 0.05, 1.5)?;
        check::range(&f("tyre_friction_slide"), self.floor.tyre_friction_slide, 0.05, 1.5)?;
        if self.floor.tyre_friction_slide > self.floor.tyre_friction_peak {
            return Err(ParamError {
                field: f("tyre_friction_slide"),
                value: format!("{}", self.floor.tyre_friction_slide),
                allowed: format!("at most floor.tyre_friction_peak = {}", self.floor.tyre_friction_peak),
            });
        }
        check::range(&f("rolling_resistance"), self.floor.rolling_resistance, 0.0, 0.5)?;
        check::range(&f("stiffness_n_per_m"), self.floor.stiffness_n_per_m, 1e4, 1e10)?;
        check::range(&f("steel_friction"), self.floor.steel_friction, 0.0, 1.5)?;
        check::range(&f("roughness_sd_m"), self.floor.roughness_sd_m, 0.0, 0.5)?;
        check::range(&f("roughness_length_m"), self.floor.roughness_length_m, 0.1, 10.0)?;
        check::range(&f("stiffness_log_sd"), self.floor.stiffness_log_sd, 0.0, 2.0)?;
        Ok(())
    }
}
