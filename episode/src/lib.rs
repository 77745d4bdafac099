//! The loader-gym episode layer: a plant and a policy stepped together at the
//! control period (`Simulator`), one dig recorder for every way of running a dig
//! (`DigRecorder`), the seeded parallel harness (`run_batch`), per-episode domain
//! randomisation, and the field study's setup of each machine (`StudySetup`).
//!
//! It sits above `plant` and `controllers`, which never see each other: the plant
//! gives `Readings`, a policy turns them into a `Command`, and this crate connects
//! them. The gym envs of the server and the report's experiments run digs through it.

mod detector;
mod diagnosis;
mod harness;
mod randomisation;
mod recorder;
mod simulator;
mod study;

pub use detector::DigDetector;
pub use diagnosis::Diagnosis;
pub use harness::{Episode, EpisodeOptions, TraceRow, default_threads, run_batch, run_episode, run_on, run_watched};
pub use randomisation::Randomisation;
pub use recorder::DigRecorder;
pub use simulator::Simulator;
pub use study::{STUDY_SETUPS, StudySetup};
