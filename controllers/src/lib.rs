//! Loading controllers for loader-gym: the field study's admittance-based autonomous
//! loading controller (ALC) with its three admittance laws, the saturated and
//! operator baselines (a scripted rhythm and an expert from the literature), and the
//! dig-efficiency metrics.
//!
//! A policy maps `Readings` (what a real machine's sensors give) plus its own state
//! to a `Command`; gains are immutable, phase, integrators and timers live in the
//! state. Policies know nothing of gRPC, never read the plant's `Truth`, and never
//! hold a plant: the episode layer (`loader-gym-episode`) connects the two.

mod admittance;
mod alc;
mod alc_params;
mod by_name;
mod dig_law;
mod expert;
mod metrics;
mod operator;
mod policy;
mod pose_control;
mod presets;
mod valve_map;

pub use admittance::{AdmittanceLaw, AdmittanceState};
pub use alc::{Alc, AlcState};
pub use alc_params::{AlcParams, Pose, StuckParams};
pub use by_name::param_names;
pub use dig_law::{DigLaw, DigLawState};
pub use expert::{ExpertParams, ExpertState};
pub use metrics::{Cause, DigMetrics, Outcome, Stat, Summary, WorkSample, dig_work, work_unit};
pub use operator::{OperatorParams, OperatorState};
pub use policy::{Failure, Phase, Policy};
pub use pose_control::PoseControl;
pub use presets::{POLICY_PRESETS, alc_preset, entry_pose, policies_for, valve_map};
pub use valve_map::ValveMap;
