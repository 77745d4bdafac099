//! A skilled human operator's dig on the ST14, as the field study describes it: the
//! bucket pumped rhythmically, the valve between closed and open, never curling down.
//! A person, not a metronome: the operator reacts to entry after a delay, keeps a
//! rhythm and duty of their own on each dig (run-to-run variation), varies every
//! cycle a little, and breaks out where they judge the bucket full rather than at a
//! fixed extension (the study moved the ALC's breakout from 0.50 to 0.52 m because
//! curling further kicks more rock in: an operator who breaks out by eye, earlier
//! and less consistently, loads less and less consistently). Every number is an estimate of human timing (the study gives
//! none): simple reaction times 0.3-0.7 s, a pumping rhythm near 1.5 s, cycle-to-cycle
//! timing variation of 10-20 % for a practised rhythmic motor task.

use loader_gym_plant::{ParamError, Rng, check};
use serde::{Deserialize, Serialize};

/// The operator's habits, as means and spreads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperatorParams {
    /// Mean period of one close-open cycle [s].
    pub period_s: f64,
    /// Mean fraction of the period the valve is open [-].
    pub open_fraction: f64,
    /// Valve command while open [-].
    pub open_command: f64,
    /// Mean delay from entry to the first pump [s].
    pub reaction_s: f64,
    /// Relative standard deviation of period, duty and reaction from one dig to the next [-].
    pub run_variation: f64,
    /// Relative standard deviation of each cycle's period and duty about the dig's [-].
    pub cycle_jitter: f64,
    /// Mean of the bucket extension at which the operator breaks out, from the ALC's
    /// breakout extension [m] (negative: earlier).
    pub breakout_offset_m: f64,
    /// Standard deviation of the bucket extension at which the operator breaks out [m].
    pub breakout_sd_m: f64,
}

impl OperatorParams {
    /// Checks ranges; `prefix` is the dotted path.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let p = |f: &str| check::path(prefix, f);
        check::positive(&p("period_s"), self.period_s, 60.0)?;
        check::range(&p("open_fraction"), self.open_fraction, 0.0, 1.0)?;
        check::range(&p("open_command"), self.open_command, -1.0, 1.0)?;
        check::range(&p("reaction_s"), self.reaction_s, 0.0, 10.0)?;
        check::range(&p("run_variation"), self.run_variation, 0.0, 0.5)?;
        check::range(&p("cycle_jitter"), self.cycle_jitter, 0.0, 0.5)?;
        check::range(&p("breakout_offset_m"), self.breakout_offset_m, -0.5, 0.5)?;
        check::range(&p("breakout_sd_m"), self.breakout_sd_m, 0.0, 0.2)
    }
}

/// This dig's operator: habits drawn for the dig, and where the current cycle is.
#[derive(Debug, Clone, PartialEq)]
pub struct OperatorState {
    rng: Rng,
    period_s: f64,
    open_fraction: f64,
    reaction_s: f64,
    /// Offset of the breakout the operator judges, from the ALC's [m].
    pub breakout_offset_m: f64,
    cycle_start: f64,
    cycle_period: f64,
    cycle_open: f64,
}

/// A draw `mean * (1 + sd * N)`, kept within half to twice the mean (a person's
/// habits from dig to dig and cycle to cycle; the expert's too).
pub(crate) fn varied(rng: &mut Rng, mean: f64, sd: f64) -> f64 {
    (mean * (1.0 + sd * rng.normal())).clamp(0.5 * mean, 2.0 * mean)
}

impl OperatorState {
    /// The operator on the dig from `seed`.
    pub fn new(p: &OperatorParams, seed: u64) -> Self {
        let mut rng = Rng::stream(seed, loader_gym_plant::streams::OPERATOR);
        let period_s = varied(&mut rng, p.period_s, p.run_variation);
        let open_fraction = varied(&mut rng, p.open_fraction, p.run_variation).min(1.0);
        let reaction_s = varied(&mut rng, p.reaction_s, p.run_variation);
        let breakout_offset_m = p.breakout_offset_m + p.breakout_sd_m * rng.normal();
        OperatorState {
            rng,
            period_s,
            open_fraction,
            reaction_s,
            breakout_offset_m,
            cycle_start: 0.0,
            cycle_period: period_s,
            cycle_open: open_fraction * period_s,
        }
    }

    /// The valve command `since_entry` seconds into the dig.
    pub fn command(&mut self, p: &OperatorParams, since_entry: f64) -> f64 {
        let t = since_entry - self.reaction_s;
        if t < 0.0 {
            return 0.0;
        }
        while t >= self.cycle_start + self.cycle_period {
            self.cycle_start += self.cycle_period;
            self.cycle_period = varied(&mut self.rng, self.period_s, p.cycle_jitter);
            self.cycle_open = (varied(&mut self.rng, self.open_fraction, p.cycle_jitter) * self.cycle_period).min(self.cycle_period);
        }
        if t - self.cycle_start < self.cycle_open { p.open_command } else { 0.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn habits(run: f64, jitter: f64) -> OperatorParams {
        OperatorParams {
            period_s: 1.0,
            open_fraction: 0.5,
            open_command: 1.0,
            reaction_s: 0.5,
            run_variation: run,
            cycle_jitter: jitter,
            breakout_offset_m: 0.0,
            breakout_sd_m: 0.0,
        }
    }

    #[test]
    fn a_metronome_operator_pumps_between_closed_and_open_after_reacting() {
        let p = habits(0.0, 0.0);
        let mut s = OperatorState::new(&p, 1);
        let cmds: Vec<f64> = (0..10).map(|i| s.command(&p, i as f64 * 0.25)).collect();
        assert_eq!(cmds, vec![0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0]);
    }

    #[test]
    fn a_person_varies_from_dig_to_dig_and_cycle_to_cycle_but_repeats_with_the_seed() {
        let p = habits(0.2, 0.15);
        let open_time = |seed: u64| {
            let mut s = OperatorState::new(&p, seed);
            (0..400).map(|i| s.command(&p, i as f64 * 0.05)).sum::<f64>() * 0.05
        };
        let times: Vec<f64> = (1..20).map(open_time).collect();
        assert_eq!(open_time(3), times[2]);
        let spread = times.iter().cloned().fold(f64::MIN, f64::max) - times.iter().cloned().fold(f64::MAX, f64::min);
        assert!(spread > 0.5, "open time over 20 s varies between digs: {times:?}");
        assert!(times.iter().all(|t| *t > 4.0 && *t < 16.0), "{times:?}");
    }
}
