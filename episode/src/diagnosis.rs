//! Why a dig failed, from the simulator's ground truth: what the bucket met on the
//! way in (floor, spill, front axle lifted) and what held it in the last seconds of
//! the dig (a relief, an oversize fragment, the law's own demand driven to zero, or
//! none of them: held below the relief with its valve open). The controller's
//! `Failure` says what it saw; this says the physical mechanism.

use loader_gym_controllers::{Cause, Failure, Phase};
use loader_gym_plant::Truth;

/// How recent a relief or oversize contact must be to explain a stall, and the time
/// constant over which the law's demand is averaged [s].
const RECENT_S: f64 = 3.0;
/// Curl of the bucket cylinder within `RECENT_S` below which a dig that ran out of
/// time had stalled rather than been slow [m] (2 cm in 3 s: creeping at the ALC's
/// stuck tolerance of 4 mm/s with its error near zero).
const PROGRESS_M: f64 = 0.02;
/// The law's mean demand (share of full valve, signed) below which it asks for no
/// curl: a tenth of full scale, 1.2 mm/s on the R520S and 0.5 mm/s on the ST14, under
/// the ALC's stuck tolerance of 4 mm/s; a two-sided law hovering about its target
/// curls back and down in turn and asks for none on the mean [-].
const IDLE_DEMAND: f64 = 0.1;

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
    /// The law's demand averaged over the recent dig, stuck waits left out (time
    /// constant `RECENT_S`) [-].
    demand: f64,
    last_time: Option<f64>,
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
            demand: 0.0,
            last_time: None,
        }
    }

    /// Records one control step: the phase after the policy acted, the truth, the dig
    /// law's demand (`Policy::dig_demand`), the time.
    pub fn record(&mut self, phase: Phase, t: &Truth, demand: f64, time_s: f64) {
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
            // The law's demand while it drives the dig (in neutral, the machine
            // springing back off the pile raises the error by design).
            let dt = self.last_time.map_or(0.0, |l| time_s - l);
            if phase == Phase::Dig {
                self.demand += (demand - self.demand) * (dt / RECENT_S).min(1.0);
            }
            self.last_time = Some(time_s);
        }
    }

    /// The mechanism of `failure` at `time_s`.
    pub fn cause(&self, failure: Failure, time_s: f64) -> Cause {
        match failure {
            Failure::EntryForceNotReached if self.spill_contact => Cause::Spillage,
            Failure::EntryForceNotReached if self.floor_contact => Cause::FloorStrike,
            Failure::EntryForceNotReached => Cause::ShortThrust,
            Failure::Stalled | Failure::DigTimeout if time_s - self.last_oversize < RECENT_S => Cause::Oversize,
            Failure::Stalled | Failure::DigTimeout if time_s - self.last_relief < RECENT_S => Cause::ReliefStall,
            // Out of time while still curling (the stuck handling's kicks count):
            // slow, not stalled.
            Failure::DigTimeout if time_s - self.progress.1 < RECENT_S => Cause::Timeout,
            // Standing still (or stalling again and again): the law's own stall only
            // when, on the mean over the recent dig, it asked for no curl.
            Failure::Stalled | Failure::DigTimeout if self.demand.abs() < IDLE_DEMAND => Cause::LawStall,
            Failure::Stalled | Failure::DigTimeout => Cause::Held,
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
        assert_eq!(d.cause(Failure::EntryForceNotReached, 20.0), Cause::ShortThrust);
        d.record(Phase::Approach, &at(12e3, 10e3, true), 0.0, 5.0);
        assert_eq!(d.cause(Failure::EntryForceNotReached, 20.0), Cause::Spillage);
        let mut d = Diagnosis::new(21e6);
        d.record(Phase::Approach, &at(12e3, 1e3, false), 0.0, 5.0);
        assert_eq!(d.cause(Failure::EntryForceNotReached, 20.0), Cause::FloorStrike);
        // Floor contact while digging says nothing about entry.
        let mut d = Diagnosis::new(21e6);
        d.record(Phase::Dig, &at(12e3, 0.0, true), 0.0, 5.0);
        assert_eq!(d.cause(Failure::EntryForceNotReached, 20.0), Cause::ShortThrust);
    }

    #[test]
    fn a_stall_is_put_down_to_a_recent_relief_or_oversize_or_to_the_law() {
        let relief = Truth { bucket_stalled: true, supply_pa: 21e6, bucket_extension_m: 0.1, ..Truth::default() };
        let still = Truth { bucket_extension_m: 0.1, ..Truth::default() };
        let mut d = Diagnosis::new(21e6);
        d.record(Phase::Dig, &relief, 1.0, 10.0);
        assert_eq!(d.cause(Failure::Stalled, 11.0), Cause::ReliefStall);
        // Long after the relief: the law's stall only if it asked for no curl.
        for i in 0..20 {
            d.record(Phase::Dig, &still, 0.02, 11.0 + 0.4 * i as f64);
        }
        assert_eq!(d.cause(Failure::Stalled, 20.0), Cause::LawStall, "the relief was long ago, the law idle");
        d.record(Phase::Dig, &Truth { oversize_contact: true, ..still }, 0.0, 19.0);
        assert_eq!(d.cause(Failure::Stalled, 20.0), Cause::Oversize);
    }

    #[test]
    fn standing_still_under_demand_is_held_and_only_an_idle_law_is_a_law_stall() {
        let still = Truth { bucket_extension_m: 0.1, ..Truth::default() };
        let run = |demand: f64| {
            let mut d = Diagnosis::new(21e6);
            for i in 0..100 {
                d.record(Phase::Dig, &still, demand, 0.1 * i as f64);
            }
            d
        };
        assert_eq!(run(0.6).cause(Failure::Stalled, 10.0), Cause::Held, "valve open, no relief");
        assert_eq!(run(0.6).cause(Failure::DigTimeout, 10.0), Cause::Held);
        assert_eq!(run(0.0).cause(Failure::Stalled, 10.0), Cause::LawStall, "error driven to zero");
        assert_eq!(run(-0.05).cause(Failure::DigTimeout, 10.0), Cause::LawStall);
        // Demand ceasing for a moment does not make a law stall; hovering about the
        // target (curling back and down in turn) does.
        let mut d = run(0.6);
        d.record(Phase::Dig, &still, 0.0, 10.1);
        assert_eq!(d.cause(Failure::Stalled, 10.1), Cause::Held);
        let mut d = Diagnosis::new(21e6);
        for i in 0..100 {
            d.record(Phase::Dig, &still, if i % 2 == 0 { 0.5 } else { -0.5 }, 0.1 * i as f64);
        }
        assert_eq!(d.cause(Failure::Stalled, 10.0), Cause::LawStall);
        // The stuck handling's neutral waits raise the error by design: left out.
        let mut d = Diagnosis::new(21e6);
        for i in 0..100 {
            let phase = if i % 3 == 0 { Phase::StuckWait } else { Phase::Dig };
            d.record(phase, &still, if phase == Phase::Dig { 0.0 } else { 0.9 }, 0.1 * i as f64);
        }
        assert_eq!(d.cause(Failure::Stalled, 10.0), Cause::LawStall);
    }

    #[test]
    fn a_timeout_while_curling_is_a_timeout() {
        let mut d = Diagnosis::new(21e6);
        for i in 0..40 {
            d.record(Phase::Dig, &Truth { bucket_extension_m: 0.1 + 0.02 * i as f64, ..Truth::default() }, 0.0, i as f64 * 0.5);
        }
        assert_eq!(d.cause(Failure::DigTimeout, 20.0), Cause::Timeout);
        assert_eq!(d.cause(Failure::DigTimeout, 30.0), Cause::LawStall, "standing still since 19.5 s");
    }
}
