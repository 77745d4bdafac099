//! A skilled operator as the earthmoving literature describes one, in place of a
//! scripted rhythm and a coded breakout offset. The person
//! - feels the dig: the boom force (what the machine's pitch, engine note and seat
//!   tell them) through a perception lag; the harder the pile pushes, the longer each
//!   pump of the bucket stays open, an admittance by hand (the field study reads the
//!   expert's behaviour as admittance-like);
//! - pumps the bucket, the valve between closed and open (the study's observation of
//!   the ST14's operator), and never curls down;
//! - lifts the boom for traction when the machine stops advancing against the pile
//!   (the lift-when-stalled event of Filla's event-driven operator model, 2005), which
//!   loads the front axle and raises the lip through the material;
//! - breaks out where they judge the bucket full: at the ALC's breakout extension on
//!   the mean, give or take their eye.
//!
//! Nothing is offset from the ALC, so whatever the ALC gains over this operator
//! comes out of the dig. Every number is an estimate: human reaction 0.3-0.7 s, a
//! pumping rhythm near 1.5 s, 10-20 % cycle-to-cycle timing variation for a
//! practised rhythmic motor task, perception lag of force cues 0.2-0.5 s.

use loader_gym_plant::{ParamError, Readings, Rng, check};
use serde::{Deserialize, Serialize};

use crate::operator::varied;

/// The operator's habits, as means and spreads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpertParams {
    /// Mean period of one close-open pump [s].
    pub period_s: f64,
    /// Fraction of the period the valve is open when the felt force is `feel_force` [-].
    pub open_fraction: f64,
    /// Fraction of the period the valve is open with no force felt [-].
    pub min_open_fraction: f64,
    /// Valve command while open [-].
    pub open_command: f64,
    /// Boom force at which the operator pumps at `open_fraction` [sensed units].
    pub feel_force: f64,
    /// Time constant of the operator's perception of the force [s].
    pub feel_lag_s: f64,
    /// Mean delay from entry to the first pump [s].
    pub reaction_s: f64,
    /// Relative standard deviation of period, duty and reaction from one dig to the next [-].
    pub run_variation: f64,
    /// Relative standard deviation of each pump's period and duty about the dig's [-].
    pub cycle_jitter: f64,
    /// Wheel speed under which the machine has stopped against the pile [m/s].
    pub stop_speed_mps: f64,
    /// Time stopped before the operator lifts [s].
    pub stop_time_s: f64,
    /// Boom valve command of a lift [-].
    pub lift_command: f64,
    /// Length of one lift [s].
    pub lift_s: f64,
    /// Standard deviation of the bucket extension at which the operator judges the
    /// bucket full, about the ALC's breakout extension [m].
    pub breakout_sd_m: f64,
}

impl ExpertParams {
    /// Checks ranges; `prefix` is the dotted path.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let p = |f: &str| check::path(prefix, f);
        check::positive(&p("period_s"), self.period_s, 60.0)?;
        check::range(&p("open_fraction"), self.open_fraction, 0.0, 1.0)?;
        check::range(&p("min_open_fraction"), self.min_open_fraction, 0.0, self.open_fraction)?;
        check::range(&p("open_command"), self.open_command, 0.0, 1.0)?;
        check::positive(&p("feel_force"), self.feel_force, 1e9)?;
        check::range(&p("feel_lag_s"), self.feel_lag_s, 0.0, 10.0)?;
        check::range(&p("reaction_s"), self.reaction_s, 0.0, 10.0)?;
        check::range(&p("run_variation"), self.run_variation, 0.0, 0.5)?;
        check::range(&p("cycle_jitter"), self.cycle_jitter, 0.0, 0.5)?;
        check::range(&p("stop_speed_mps"), self.stop_speed_mps, 0.0, 2.0)?;
        check::range(&p("stop_time_s"), self.stop_time_s, 0.0, 60.0)?;
        check::range(&p("lift_command"), self.lift_command, 0.0, 1.0)?;
        check::range(&p("lift_s"), self.lift_s, 0.0, 10.0)?;
        check::range(&p("breakout_sd_m"), self.breakout_sd_m, 0.0, 0.2)
    }
}

/// This dig's operator: habits drawn for the dig, what they feel, where the pump is.
#[derive(Debug, Clone, PartialEq)]
pub struct ExpertState {
    rng: Rng,
    period_s: f64,
    open_fraction: f64,
    reaction_s: f64,
    /// Offset of the breakout the operator judges, from the ALC's [m].
    pub breakout_offset_m: f64,
    felt: Option<f64>,
    cycle_start: f64,
    cycle_period: f64,
    cycle_jitter: f64,
    stopped_since: Option<f64>,
    lift_until: f64,
}

impl ExpertState {
    /// The operator on the dig from `seed`.
    pub fn new(p: &ExpertParams, seed: u64) -> Self {
        let mut rng = Rng::stream(seed, loader_gym_plant::streams::OPERATOR);
        let period_s = varied(&mut rng, p.period_s, p.run_variation);
        let open_fraction = varied(&mut rng, p.open_fraction, p.run_variation).min(1.0);
        let reaction_s = varied(&mut rng, p.reaction_s, p.run_variation);
        let breakout_offset_m = p.breakout_sd_m * rng.normal();
        ExpertState {
            rng,
            period_s,
            open_fraction,
            reaction_s,
            breakout_offset_m,
            felt: None,
            cycle_start: 0.0,
            cycle_period: period_s,
            cycle_jitter: 1.0,
            stopped_since: None,
            lift_until: f64::NEG_INFINITY,
        }
    }

    /// Bucket and boom valve commands for readings `r`, `dt` after the previous call
    /// and `since_entry` seconds into the dig.
    pub fn command(&mut self, p: &ExpertParams, r: &Readings, dt: f64, since_entry: f64) -> (f64, f64) {
        let felt = match self.felt {
            None => r.boom_force,
            Some(f) if p.feel_lag_s > 0.0 => f + (r.boom_force - f) * (dt / p.feel_lag_s).min(1.0),
            Some(_) => r.boom_force,
        };
        self.felt = Some(felt);
        let t = since_entry - self.reaction_s;
        if t < 0.0 {
            return (0.0, 0.0);
        }
        // Stopped against the pile for a while: lift for traction, then watch again.
        if since_entry < self.lift_until || r.wheel_speed_mps.abs() >= p.stop_speed_mps {
            self.stopped_since = None;
        } else {
            let since = *self.stopped_since.get_or_insert(since_entry);
            if since_entry - since >= p.stop_time_s {
                self.lift_until = since_entry + p.lift_s;
            }
        }
        let boom = if since_entry < self.lift_until { p.lift_command } else { 0.0 };
        while t >= self.cycle_start + self.cycle_period {
            self.cycle_start += self.cycle_period;
            self.cycle_period = varied(&mut self.rng, self.period_s, p.cycle_jitter);
            self.cycle_jitter = varied(&mut self.rng, 1.0, p.cycle_jitter);
        }
        // The pump's duty follows the felt force: longer open the harder it pushes.
        let scale = self.open_fraction / p.open_fraction.max(f64::EPSILON);
        let duty = (scale * (p.min_open_fraction + (p.open_fraction - p.min_open_fraction) * felt.max(0.0) / p.feel_force)).clamp(0.0, 1.0);
        let open = (duty * self.cycle_jitter).min(1.0) * self.cycle_period;
        let bucket = if t - self.cycle_start < open { p.open_command } else { 0.0 };
        (bucket, boom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn habits() -> ExpertParams {
        ExpertParams {
            period_s: 1.0,
            open_fraction: 0.5,
            min_open_fraction: 0.1,
            open_command: 1.0,
            feel_force: 100e3,
            feel_lag_s: 0.0,
            reaction_s: 0.0,
            run_variation: 0.0,
            cycle_jitter: 0.0,
            stop_speed_mps: 0.05,
            stop_time_s: 1.0,
            lift_command: 0.6,
            lift_s: 0.5,
            breakout_sd_m: 0.0,
        }
    }

    fn open_share(p: &ExpertParams, force: f64, speed: f64) -> (f64, f64) {
        let mut s = ExpertState::new(p, 1);
        let r = Readings { boom_force: force, wheel_speed_mps: speed, ..Readings::default() };
        let (mut bucket, mut boom) = (0.0, 0.0);
        for i in 0..200 {
            let (b, l) = s.command(p, &r, 0.05, 0.05 * i as f64);
            bucket += b / 200.0;
            boom += l / 200.0;
        }
        (bucket, boom)
    }

    #[test]
    fn the_harder_the_pile_pushes_the_longer_each_pump_stays_open() {
        let p = habits();
        let (low, _) = open_share(&p, 0.0, 1.0);
        let (mid, _) = open_share(&p, 100e3, 1.0);
        let (high, _) = open_share(&p, 200e3, 1.0);
        assert!((low - 0.1).abs() < 0.03, "no force felt: {low}");
        assert!((mid - 0.5).abs() < 0.03, "at the feel force: {mid}");
        assert!(high > 0.85, "twice the feel force: {high}");
    }

    #[test]
    fn a_machine_stopped_against_the_pile_gets_its_boom_lifted() {
        let p = habits();
        let (_, moving) = open_share(&p, 100e3, 0.3);
        let (_, stopped) = open_share(&p, 100e3, 0.0);
        assert_eq!(moving, 0.0);
        // A lift of 0.5 s after each 1 s stopped: a third of the time at 0.6.
        assert!((stopped - 0.2).abs() < 0.03, "{stopped}");
    }

    #[test]
    fn each_dig_its_own_judgement_of_a_full_bucket_centred_on_the_alcs() {
        let p = ExpertParams { breakout_sd_m: 0.02, ..habits() };
        let offsets: Vec<f64> = (0..200).map(|s| ExpertState::new(&p, s).breakout_offset_m).collect();
        let mean = offsets.iter().sum::<f64>() / 200.0;
        assert!(mean.abs() < 0.005, "{mean}");
        assert!(offsets.iter().any(|o| o.abs() > 0.02));
    }
}
