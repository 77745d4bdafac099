//! Loading controllers for loader-gym: the field study's admittance-based autonomous
//! loading controller (ALC) with its three admittance laws, the saturated and
//! operator baselines, dig-efficiency metrics, and a parallel experiment harness.
//!
//! A policy maps `Readings` (what a real machine's sensors give) plus its own state
//! to a `Command`; gains are immutable, phase, integrators and timers live in the
//! state. Policies know nothing of gRPC, and never read the plant's `Truth`.

mod admittance;
mod alc;
mod dig_law;
mod harness;
mod metrics;
mod policy;
mod pose_control;
mod presets;
mod valve_map;

pub use admittance::{AdmittanceLaw, AdmittanceState};
pub use alc::{Alc, AlcParams, AlcState, Pose, StuckParams};
pub use dig_law::DigLaw;
pub use harness::{Episode, EpisodeOptions, TraceRow, default_threads, run_batch, run_episode, run_on};
pub use metrics::{DigMetrics, Outcome, Stat, Summary, WorkSample, dig_work, work_unit};
pub use policy::{Failure, Phase, Policy};
pub use pose_control::PoseControl;
pub use presets::{POLICY_PRESETS, alc_preset, entry_pose, policies_for, valve_map};
pub use valve_map::ValveMap;
