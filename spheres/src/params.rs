//! The sphere solver's settings, apart from the world it steps.

use serde::{Deserialize, Serialize};

use loader_gym_params::ParamError;
use loader_gym_params::check;

/// How `SphereWorld::step` steps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverParams {
    /// Physics step [s]. Default 0.01, the rock and multiscale piles' step.
    pub dt_s: f64,
    /// Substeps per step [-]. Default 2, as the rock piles' rapier solver iterations.
    pub substeps: usize,
    /// Gravity along z [m/s^2]. Default -9.81.
    pub gravity_mps2: f64,
    /// Contact stiffness as a natural frequency [Hz]. Default 30 (Box2D v3's), well
    /// under the substep rate (100 Hz at the defaults) so that the soft solve is stable.
    pub contact_hz: f64,
    /// Contact damping ratio [-]. Default 10 (Box2D v3's): overdamped, no bounce.
    pub contact_damping_ratio: f64,
    /// The most a contact pushes overlapping bodies apart [m/s]. Default 3.
    pub max_push_mps: f64,
    /// Bodies closer than this are in contact for the step (speculative contact) [m].
    /// Default 0.02.
    pub margin_m: f64,
    /// Rolling resistance [-]: the moment resisting relative rotation is at most this
    /// times the contact's rolling radius times its normal force, so a sphere rolls
    /// down a slope once the slope's tangent exceeds it. Default 0.3: a heap of 0.26 m
    /// spheres poured against a wall stands with a 22 degree face (docs/perf).
    /// A layer of spheres on a 40 degree face rolls down at 0.6 and holds at 0.9
    /// (tested): a coarse layer on the presets' 37-40 degree faces needs about 0.9,
    /// spheres standing in for blocky fragments that slide rather than roll.
    /// Estimate, to be calibrated against a pile's face angle and flow.
    pub rolling_resistance: f64,
    /// Linear and angular damping of every sphere [1/s]. Default 0; a pour may damp
    /// its spheres (as the rock piles' pours do, 2 /s) so they come to rest where
    /// they land rather than roll down the face.
    pub damping_per_s: f64,
}

impl Default for SolverParams {
    fn default() -> Self {
        SolverParams {
            dt_s: 0.01,
            substeps: 2,
            gravity_mps2: -9.81,
            contact_hz: 30.0,
            contact_damping_ratio: 10.0,
            max_push_mps: 3.0,
            margin_m: 0.02,
            rolling_resistance: 0.3,
            damping_per_s: 0.0,
        }
    }
}

impl SolverParams {
    /// Checks every setting; `prefix` is the dotted path.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let p = |f: &str| check::path(prefix, f);
        check::positive(&p("dt_s"), self.dt_s, 0.1)?;
        check::range(&p("substeps"), self.substeps as f64, 1.0, 64.0)?;
        check::range(&p("gravity_mps2"), self.gravity_mps2, -100.0, 100.0)?;
        // The soft contact needs its period to span several substeps.
        let substep_hz = self.substeps as f64 / self.dt_s;
        check::positive(&p("contact_hz"), self.contact_hz, 0.5 * substep_hz)?;
        check::positive(&p("contact_damping_ratio"), self.contact_damping_ratio, 100.0)?;
        check::positive(&p("max_push_mps"), self.max_push_mps, 100.0)?;
        check::range(&p("margin_m"), self.margin_m, 0.0, 1.0)?;
        check::range(&p("rolling_resistance"), self.rolling_resistance, 0.0, 10.0)?;
        check::range(&p("damping_per_s"), self.damping_per_s, 0.0, 100.0)
    }
}
