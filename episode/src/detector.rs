//! The dig's phase from the readings alone, as the ALC would judge it, for episodes
//! in which an agent drives the whole machine: entry when the sensed boom force
//! first crosses the entry threshold, breakout when the bucket extension then reaches
//! the breakout extension.

use loader_gym_controllers::Phase;
use loader_gym_plant::Readings;

/// Entry and breakout thresholds and what has been crossed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DigDetector {
    entry_force: f64,
    breakout_extension_m: f64,
    entered: bool,
    broke_out: bool,
}

impl DigDetector {
    /// A detector with the ALC's entry force [sensed units] and breakout extension [m].
    pub fn new(entry_force: f64, breakout_extension_m: f64) -> Self {
        DigDetector { entry_force, breakout_extension_m, entered: false, broke_out: false }
    }

    /// The phase after these readings: `Approach` before entry, `Dig` after, then
    /// `WeighPose` from breakout on (both may be crossed by one reading).
    pub fn observe(&mut self, r: &Readings) -> Phase {
        if !self.entered && r.boom_force > self.entry_force {
            self.entered = true;
        }
        if self.entered && !self.broke_out && r.bucket_extension_m >= self.breakout_extension_m {
            self.broke_out = true;
        }
        match (self.entered, self.broke_out) {
            (false, _) => Phase::Approach,
            (true, false) => Phase::Dig,
            (true, true) => Phase::WeighPose,
        }
    }
}
