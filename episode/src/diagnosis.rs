//! Why a dig failed, from the simulator's ground truth: what the bucket met on the
//! way in (floor, spill, front axle lifted) and what held it in the last seconds of
//! the dig (a relief, an oversize fragment, or neither: the law's own stall). The
//! controller's `Failure` says what it saw; this says the physical mechanism.

use loader_gym_controllers::{Cause, Failure, Phase};
use loader_gym_plant::Truth;

/// How recent a relief or oversize contact must be to explain a stall [s].
const RECENT_S: f64 = 3.0;
/// Curl of the bucket cylinder within `RECENT_S` below which a dig that ran out of
/// time had stalled rather than been slow [m] (2 cm in 3 s: creeping at the ALC's
/// stuck tolerance of 4 mm/s with its error near zero).
const PROGRESS_M: f64 = 0.02;

/// What the dig met so far.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Diagnosis {
    supply_max_pa: f64,
    floor_contact: bool,
    spill_contact: bool,
    last_relief: f64,
    last_oversize: f64,
    /// Bucket extension and time of the last `PROGRESS_M` of curl [m, s].
    progress: (f64, f64),
}

impl Diagnosis {
    /// A diagnosis for a machine whose supply peaks at `supply_max_pa`.
    pub fn new(supply_max_pa: f64) -> Self {
        Diagnosis {
            supply_max_pa,
            floor_contact: false,
            spill_contact: false,
            last_relief: f64::NEG_INFINITY,
            last_oversize: f64::NEG_INFINITY,
            progress: (f64::NEG_INFINITY, f64::NEG_INFINITY),
        }
    }

    /// Records one control step: the phase after the policy acted, the truth, the time.
    pub fn record(&mut self, phase: Phase, t: &Truth, time_s: f64) {
        if phase == Phase::Approach && (t.floor_force_n > 0.0 || t.front_lifted) {
            // The spill carried most of it: the bucket rode on spilled material.
            if t.spill_force_n > 0.5 * t.floor_force_n && t.spill_force_n > 0.0 {
                self.spill_contact = true;
            } else {
                self.floor_contact = true;
            }
        }
        if phase.is_digging() {
            let bucket_at_relief = t.bucket_stalled && t.supply_pa >= 0.99 * self.supply_max_pa;
            if bucket_at_relief || t.boom_relieving {
                self.last_relief = time_s;
            }
            if t.oversize_contact {
                self.last_oversize = time_s;
            }
            if t.bucket_extension_m > self.progress.0 + PROGRESS_M {
                self.progress = (t.bucket_extension_m, time_s);
            }
        }
    }

    /// The mechanism of `failure` at `time_s`, after `stuck_loops` of the ALC's stuck
    /// handling.
    pub fn cause(&self, failure: Failure, time_s: f64, stuck_loops: u32) -> Cause {
        match failure {
            Failure::EntryForceNotReached if self.spill_contact => Cause::Spillage,
            Failure::EntryForceNotReached if self.floor_contact => Cause::FloorStrike,
            Failure::EntryForceNotReached => Cause::ShortThrust,
            Failure::Stalled | Failure::DigTimeout if time_s - self.last_oversize < RECENT_S => Cause::Oversize,
            Failure::Stalled | Failure::DigTimeout if time_s - self.last_relief < RECENT_S => Cause::ReliefStall,
            Failure::Stalled => Cause::LawStall,
            // Out of time with the bucket standing still, or stalling again and again
            // (the controller had to shift to neutral): the law's own stall.
            Failure::DigTimeout if time_s - self.progress.1 >= RECENT_S || stuck_loops > 0 => Cause::LawStall,
            Failure::DigTimeout => Cause::Timeout,
            Failure::LiftCapacityExceeded => Cause::LiftCapacity,
            Failure::PlantEnded => Cause::PlantEnded,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(floor: f64, spill: f64, lifted: bool) -> Truth {
        Truth { floor_force_n: floor, spill_force_n: spill, front_lifted: lifted, ..Truth::default() }
    }

    #[test]
    fn an_entry_failure_is_put_down_to_what_the_bucket_met_on_the_way_in() {
        let mut d = Diagnosis::new(21e6);
        assert_eq!(d.cause(Failure::EntryForceNotReached, 20.0, 0), Cause::ShortThrust);
        d.record(Phase::Approach, &at(12e3, 10e3, true), 5.0);
        assert_eq!(d.cause(Failure::EntryForceNotReached, 20.0, 0), Cause::Spillage);
        let mut d = Diagnosis::new(21e6);
        d.record(Phase::Approach, &at(12e3, 1e3, false), 5.0);
        assert_eq!(d.cause(Failure::EntryForceNotReached, 20.0, 0), Cause::FloorStrike);
        // Floor contact while digging says nothing about entry.
        let mut d = Diagnosis::new(21e6);
        d.record(Phase::Dig, &at(12e3, 0.0, true), 5.0);
        assert_eq!(d.cause(Failure::EntryForceNotReached, 20.0, 0), Cause::ShortThrust);
    }

    #[test]
    fn a_stall_is_put_down_to_a_recent_relief_or_oversize_or_to_the_law() {
        let relief = Truth { bucket_stalled: true, supply_pa: 21e6, bucket_extension_m: 0.1, ..Truth::default() };
        let mut d = Diagnosis::new(21e6);
        d.record(Phase::Dig, &relief, 10.0);
        assert_eq!(d.cause(Failure::Stalled, 11.0, 0), Cause::ReliefStall);
        assert_eq!(d.cause(Failure::Stalled, 20.0, 0), Cause::LawStall, "the relief was long ago");
        d.record(Phase::Dig, &Truth { oversize_contact: true, bucket_extension_m: 0.1, ..Truth::default() }, 19.0);
        assert_eq!(d.cause(Failure::Stalled, 20.0, 0), Cause::Oversize);
        // A timeout with the bucket still curling is a timeout; standing still, a stall.
        let mut d = Diagnosis::new(21e6);
        for i in 0..40 {
            d.record(Phase::Dig, &Truth { bucket_extension_m: 0.1 + 0.02 * i as f64, ..Truth::default() }, i as f64 * 0.5);
        }
        assert_eq!(d.cause(Failure::DigTimeout, 20.0, 0), Cause::Timeout);
        assert_eq!(d.cause(Failure::DigTimeout, 20.0, 2), Cause::LawStall, "stalled again and again");
        assert_eq!(d.cause(Failure::DigTimeout, 30.0, 0), Cause::LawStall);
    }
}
