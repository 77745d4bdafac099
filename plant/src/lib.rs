//! The loader-gym plant: a hydraulic wheel loader digging a fragmented rock pile.
//!
//! `Plant` is built from `PlantParams` (a `MachineParams`, a `PileParams`, a start
//! and a time step) and a seed, stepped with a `Command` (boom and bucket valves,
//! throttle, brake, gear), and read through `Readings`, what the machine's sensors
//! give. `Truth` holds what only a simulator knows. The plant knows nothing of
//! controllers or the network.
//!
//! Units are SI throughout (m, kg, s, N, Pa, rad); the one exception is the sensed
//! force of a machine whose `sensors.force_scale` is not 1 (the ST14's vehicle signal).

mod bucket;
mod bucket_heap;
mod calibration;
mod command;
mod config;
mod coupling;
mod divergence;
mod drivetrain;
mod error;
mod ground;
mod hydraulic_cylinder;
mod hydraulic_valve;
mod linkage;
mod loads;
mod machine;
mod machine_presets;
mod math;
pub mod pile;
mod plant;
mod plant_params;
mod rest;
mod rng;
mod root;
mod sensors;
mod state;
pub mod streams;
mod substep;
mod supply;
mod text_file;
mod truth;
mod variation;
mod view;
mod weighing;

pub use loader_gym_params::check;

pub use bucket::BucketParams;
pub use bucket_heap::BucketProfile;
pub use calibration::{calibrate_weighing, static_boom_force};
pub use command::{Command, Gear};
pub use config::{PlantConfig, load_plant_params};
pub use drivetrain::{DrivetrainParams, EngineParams, GearParams};
pub use error::{CommandError, ConfigError, EndReason, ParamError, StepError};
pub use hydraulic_cylinder::CylinderParams;
pub use hydraulic_valve::ValveParams;
pub use linkage::{LinkageCache, LinkageParams, Pose, TriangleParams};
pub use machine::{BodyParams, MachineParams};
pub use machine_presets::{MACHINE_PRESETS, machine_preset, r520s, st14};
pub use math::{MathLib, MathScope};
pub use pile::{
    AnyPile, Disc, Intake, JamParams, MultiscaleParams, MultiscalePile, PILE_PRESETS, PileModel, PileParams, RockParams, RockPile,
    jam_preset, pile_preset,
};
pub use plant::Plant;
pub use plant_params::{InitialParams, PHYSICS_STEP_RANGE_S, PlantParams, default_dt, physics_step_allowed};
pub use rng::Rng;
pub use sensors::{Readings, SensorParams};
pub use supply::{PressureSolve, SupplyParams};
pub use text_file::{CONFIG_FILE_LIMIT_BYTES, read_text_file};
pub use truth::Truth;
pub use variation::Variation;
pub use view::View;
pub use weighing::WeighingParams;
