//! Everything fixed about a plant: the machine, the pile, where an episode starts,
//! the physics step and the pile model; and the default step for a machine.

use serde::{Deserialize, Serialize};

use crate::check;
use crate::error::ParamError;
use crate::machine::MachineParams;
use crate::math::MathLib;
use crate::pile::rocks::BucketShape;
use crate::pile::{MultiscaleParams, PileModel, PileParams, RockParams};
use crate::supply::PressureSolve;

/// Where an episode starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialParams {
    /// Horizontal distance from the lip to the pile's toe [m].
    pub lip_to_toe_m: f64,
    /// Boom cylinder extension [m].
    pub boom_extension_m: f64,
    /// Bucket cylinder extension [m].
    pub bucket_extension_m: f64,
}

/// Everything fixed about a plant: machine, pile, start, time step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantParams {
    /// The machine.
    pub machine: MachineParams,
    /// The pile.
    pub pile: PileParams,
    /// The start of each episode.
    pub initial: InitialParams,
    /// Physics time step [s].
    pub dt_s: f64,
    /// Which pile model the plant digs (default: the reduced pile).
    #[serde(default)]
    pub pile_model: PileModel,
    /// How the rigid-fragment pile is built and stepped (used when `pile_model` is rocks);
    /// `PlantParams::new` takes `RockParams::for_bucket` of the machine.
    #[serde(default)]
    pub rocks: RockParams,
    /// How the multiscale pile splits its material between continuum and fragments
    /// (used when `pile_model` is multiscale; its rapier world is stepped by `rocks`).
    #[serde(default)]
    pub multiscale: MultiscaleParams,
    /// Physics steps integrated as one while nothing touches the bucket [-]. A step
    /// that starts with the bucket touching neither the pile nor the floor (nor spill
    /// on it) is integrated as one step of `free_air_steps * dt_s`, where it fits in
    /// the call's steps: the approach, the lift and the weighing, where the
    /// machine's dynamics (spool lag, drive, quasi-static hydraulics) are slow next to
    /// the step. 1 (the default): every step at `dt_s`. Allowed 1 to 16, and at most
    /// the fastest sensor's period, so no sample is lost (R520S and ST14: 4). Piles
    /// with bodies step every physics step, whatever this is: their fragments move
    /// whether or not the bucket touches them. Measured at 4 against 1, seeds 1-64 per
    /// policy (`docs/perf/2026-12-revision-evidence.md`): whole episodes 1.0-1.9x faster; every
    /// policy's mean td, Wd and Md within 1.2 % (halving `dt_s` moves them up to 1.1 %
    /// on the ST14, 2.3 % on the R520S); success equal on the ST14 and within one dig
    /// of 64 on the R520S but for Case 1 (47 against 50; at half `dt_s` 50). Over
    /// 1,000 seeds (`episode/examples/dt_check.rs`) halving the R520S's `dt_s` moves
    /// its means by at most 0.27 %, free-air steps of 4 by at most 1.1 % (`default_dt`).
    #[serde(default = "one_step")]
    pub free_air_steps: usize,
    /// How the supply finds its pressure (`PressureSolve`): bracketed (the default) or
    /// Newton's method from the last step's pressure. Both to under 1 Pa.
    #[serde(default)]
    pub pressure_solve: PressureSolve,
    /// Whose transcendental functions the plant uses (`math.rs`): the platform's
    /// (the default, every published revision) or the portable `libm`'s.
    #[serde(default, skip_serializing_if = "MathLib::is_platform")]
    pub math: MathLib,
}

fn one_step() -> usize {
    1
}

impl PlantParams {
    /// A machine and a pile with a default start 2 m from the toe, boom and bucket
    /// at a quarter and a half of their strokes, and the default step for the machine.
    pub fn new(machine: MachineParams, pile: PileParams) -> Self {
        let dt_s = default_dt(&machine);
        let initial = InitialParams {
            lip_to_toe_m: 2.0,
            boom_extension_m: 0.25 * machine.boom_cylinder.stroke_m,
            bucket_extension_m: 0.5 * machine.bucket_cylinder.stroke_m,
        };
        let rocks = RockParams::for_bucket(&machine.bucket);
        PlantParams {
            machine,
            pile,
            initial,
            dt_s,
            pile_model: PileModel::Reduced,
            rocks,
            multiscale: MultiscaleParams::default(),
            free_air_steps: 1,
            pressure_solve: PressureSolve::Bracketed,
            math: MathLib::Platform,
        }
    }

    /// The bucket as the rock world sees it: plates from the lip to the heel, the
    /// opening's height, the bucket's mass and the pile's rock-on-steel friction.
    pub fn rock_bucket(&self) -> BucketShape {
        let l = &self.machine.linkage;
        let floor = ((l.lip_m[0] - l.heel_m[0]).powi(2) + (l.lip_m[1] - l.heel_m[1]).powi(2)).sqrt();
        BucketShape {
            floor_length_m: floor,
            width_m: self.machine.bucket.width_m,
            height_m: self.machine.bucket.opening_height_m,
            plate_m: self.rocks.plate_thickness_m,
            mass_kg: self.machine.body.bucket_mass_kg,
            friction: self.pile.tool_friction,
        }
    }

    /// Checks every parameter, naming the field that is out of range.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.machine.validate("machine")?;
        self.pile.validate("pile")?;
        check::range("initial.lip_to_toe_m", self.initial.lip_to_toe_m, 0.0, 50.0)?;
        check::range("initial.boom_extension_m", self.initial.boom_extension_m, 0.0, self.machine.boom_cylinder.stroke_m)?;
        check::range("initial.bucket_extension_m", self.initial.bucket_extension_m, 0.0, self.machine.bucket_cylinder.stroke_m)?;
        check::range("dt_s", self.dt_s, 1e-4, 0.01)?;
        check::range("free_air_steps", self.free_air_steps as f64, 1.0, self.max_free_air_steps() as f64)?;
        self.rocks.validate("rocks")?;
        self.multiscale.validate("multiscale")?;
        if self.pile_model == PileModel::Multiscale {
            self.multiscale.validate_with(&self.rocks)?;
        }
        Ok(())
    }

    /// The most physics steps a free-air step may span: 16, and no longer than the
    /// fastest sensor's period (a longer step would lose samples).
    pub fn max_free_air_steps(&self) -> usize {
        ((1.0 / fastest_sensor_hz(&self.machine) / self.dt_s + 1e-9).floor() as usize).clamp(1, 16)
    }
}

/// The sampling rate of the machine's fastest sensor group [Hz].
fn fastest_sensor_hz(machine: &MachineParams) -> f64 {
    let s = &machine.sensors;
    s.extension_rate_hz.max(s.pressure_rate_hz).max(s.speed_rate_hz)
}

/// Physics steps a config may ask for instead of `default_dt` [s]: from a quarter of
/// the R520S's default to the ST14's default, the range the reduced pile's digs were
/// checked over (`episode/examples/dt_check.rs`).
pub const PHYSICS_STEP_RANGE_S: (f64, f64) = (0.0005, 0.005);

/// Whether a config may ask for the physics step `dt_s` [s]: within
/// `PHYSICS_STEP_RANGE_S` (a NaN is not).
pub fn physics_step_allowed(dt_s: f64) -> bool {
    let (lo, hi) = PHYSICS_STEP_RANGE_S;
    (lo..=hi).contains(&dt_s)
}

/// Default physics step: a quarter of the fastest sensor's period, rounded down to
/// whole milliseconds, within [1, 5] ms (R520S, 107 Hz pressures: 2 ms; ST14, 50 Hz:
/// 5 ms). The quasi-static model is stable at any of these. Under the ALC, seeds
/// 1-1,000 per policy against the same seeds at 1 ms (`episode/examples/dt_check.rs`,
/// Newton's pressure search): the ST14 at 5 ms flips 0-2 digs between success and
/// failure, its mean td and Md within 0.3 %; the R520S at 2 ms flips 2.4-4.0 % of
/// its digs (they are that sensitive), at 4 ms 5.5-7.6 %, the mean td, Wd and Md
/// within 0.6 % at either, success within a point. (With 16 seeds a step seemed to
/// move the R520S's mean td by up to 8 %: which digs succeed, and so enter the
/// mean, changes.) A config may ask for another step (`dt_s`); this default is
/// the step of every config that does not.
pub fn default_dt(machine: &MachineParams) -> f64 {
    ((250.0 / fastest_sensor_hz(machine)).floor() / 1000.0).clamp(0.001, 0.005)
}
