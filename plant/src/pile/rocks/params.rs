//! Parameters of the rigid-fragment pile: how the pile is built from the preset's
//! rock (`PileParams`) and how the rapier3d world is stepped. Defaults are chosen
//! for speed at fidelity (see the notes on each field); every one is in SI units.

use serde::{Deserialize, Serialize};

use crate::bucket::BucketParams;
use crate::check;
use crate::error::ParamError;

/// How a pile of rigid fragments is built and simulated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RockParams {
    /// Physics step of the rock world [s]; rounded to a whole number of plant steps.
    /// 10 ms: the fastest sensor (R520S pressures, 107 Hz) still sees a new force
    /// about every sample.
    pub physics_dt_s: f64,
    /// Solver substeps per physics step [-] (rapier's `num_solver_iterations`).
    pub substeps: usize,
    /// Most fragments a pile is built from [-]. A pile that would need more at its
    /// real sizes is coarse-grained: every size (mean and sd) is scaled up by the one
    /// factor that brings the count to this, so the size distribution keeps its shape
    /// and the pile its mass. With the ST14's defaults: Drift 165 granite at its own
    /// sizes (1,034 fragments), Drift 159 limestone coarse-grained; with the R520S's
    /// (`for_bucket`, 2,500): the Queen's pile coarse-grained 2.0x (the factor is in
    /// `RockPile::coarse_grain`).
    pub max_fragments: usize,
    /// Largest ordinary fragment, in standard deviations above the mean [-]; the
    /// preset's oversize fragments come on top.
    pub max_size_sd: f64,
    /// Rock-on-rock friction coefficient [-]. Estimate: 0.7, angular blasted rock
    /// (angle of repose about 35-40 deg with convex fragments).
    pub rock_friction: f64,
    /// Rock-on-rock friction while a settled pile is poured, before it is restored [-]:
    /// a low value lets the fragments pack densely, like a pile that has been driven
    /// over and rained on; an unsettled pile is poured at `rock_friction`.
    pub settling_friction: f64,
    /// Lateral clearance between each side of the bucket and the side walls that
    /// confine the pile (drift walls underground; the rest of the pile outdoors), in
    /// bucket widths [-]. 0.5: the ST14's pile is 5.6 m wide, a drift's width.
    pub side_clearance_widths: f64,
    /// Length of the pile's flat top behind the face as built, in bucket widths [-].
    /// 1.2: with Drift 165's height and face, about 185 t of granite (paper: over 200 t).
    pub top_length_widths: f64,
    /// Angular damping of every fragment [1/s]: rapier has no rolling resistance, and
    /// without it fragments on the face keep rolling down (angular rock interlocks
    /// and does not). Estimate: 1.0 stops the face from creeping within a second.
    pub rolling_damping_per_s: f64,
    /// Simulated time a pour settles for [s].
    pub settle_s: f64,
    /// Number of poured piles (seed families) per preset and settled state [-]; an
    /// episode's seed picks one.
    pub families: u32,
    /// Largest position jitter of every fragment at reset, drawn from the episode
    /// seed [m]. The pile resettles after it, so force chains differ per episode.
    pub jitter_m: f64,
    /// Simulated time the pile resettles for after the jitter at reset [s].
    pub resettle_s: f64,
    /// Fragments whose centre is farther than this from the toe are frozen (fixed
    /// bodies) once the pile has settled: only the dig zone is awake [m].
    pub freeze_beyond_m: f64,
    /// Let fragments at rest sleep (rapier islands): a touched pile wakes where it is
    /// touched. `false` keeps every unfrozen fragment awake (the benchmark's worst case).
    pub sleep: bool,
    /// Thickness of the bucket's plates in the rock world [m]: thick against the
    /// distance the bucket moves in one physics step (no CCD for kinematic motion).
    pub plate_thickness_m: f64,
}

impl Default for RockParams {
    fn default() -> Self {
        RockParams {
            physics_dt_s: 0.01,
            substeps: 2,
            max_fragments: 1500,
            max_size_sd: 1.5,
            rock_friction: 0.7,
            settling_friction: 0.3,
            side_clearance_widths: 0.5,
            top_length_widths: 1.2,
            rolling_damping_per_s: 1.0,
            settle_s: 9.0,
            families: 2,
            jitter_m: 0.002,
            resettle_s: 0.3,
            freeze_beyond_m: 8.0,
            sleep: true,
            plate_thickness_m: 0.06,
        }
    }
}

/// Heaped capacity below which a bucket gets the compact pile [m^3].
const COMPACT_BUCKET_M3: f64 = 2.0;

impl RockParams {
    /// The defaults for a machine with this bucket. A bucket of 2 m^3 heaped or more
    /// (the ST14's) gets `Default`. A compact loader's bucket (the R520S's 0.5 m^3)
    /// digs a pile that must be coarse-grained, and fragments only flow into a bucket
    /// when they are small against it: its pile is built narrower and shorter (side
    /// clearance 0.25, flat top 0.6 bucket widths) from up to 2,500 fragments, which
    /// puts the Queen's pile at a mean size of 0.13 m (coarse-grained about 2x)
    /// against a 0.55 m opening; with 1,500 fragments over the full zone it was 0.19 m
    /// and the ALC broke out nearly empty.
    pub fn for_bucket(bucket: &BucketParams) -> Self {
        if bucket.heaped_volume_m3 >= COMPACT_BUCKET_M3 {
            return RockParams::default();
        }
        RockParams { max_fragments: 2500, side_clearance_widths: 0.25, top_length_widths: 0.6, ..RockParams::default() }
    }

    /// Checks every field; `prefix` is the dotted path (e.g. `rocks`).
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let p = |f: &str| check::path(prefix, f);
        check::range(&p("physics_dt_s"), self.physics_dt_s, 0.001, 0.02)?;
        check::range(&p("substeps"), self.substeps as f64, 1.0, 16.0)?;
        check::range(&p("max_fragments"), self.max_fragments as f64, 50.0, 20000.0)?;
        check::range(&p("max_size_sd"), self.max_size_sd, 0.0, 4.0)?;
        check::range(&p("rock_friction"), self.rock_friction, 0.0, 1.5)?;
        check::range(&p("settling_friction"), self.settling_friction, 0.0, 1.5)?;
        check::range(&p("side_clearance_widths"), self.side_clearance_widths, 0.0, 3.0)?;
        check::range(&p("top_length_widths"), self.top_length_widths, 0.0, 5.0)?;
        check::range(&p("rolling_damping_per_s"), self.rolling_damping_per_s, 0.0, 20.0)?;
        check::range(&p("settle_s"), self.settle_s, 0.1, 30.0)?;
        check::range(&p("families"), self.families as f64, 1.0, 16.0)?;
        check::range(&p("jitter_m"), self.jitter_m, 0.0, 0.02)?;
        check::range(&p("resettle_s"), self.resettle_s, 0.0, 2.0)?;
        check::range(&p("freeze_beyond_m"), self.freeze_beyond_m, 0.5, 100.0)?;
        check::range(&p("plate_thickness_m"), self.plate_thickness_m, 0.01, 0.3)
    }
}
