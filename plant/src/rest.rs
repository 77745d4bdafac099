//! Steps at rest. When a physics step leaves every quantity the next step reads
//! exactly as it found it (bit for bit), with the bucket out of the pile and no
//! bodies simulated, the next step under the same command computes the same again.
//! So until the command changes, such steps only advance what still moves: time,
//! the valves' servos and spools (which creep towards their commands, inside the
//! deadband or against a cylinder at its end stop), and the sensors' samples, and
//! check the state's health as every step does; they
//! are taken whole again as soon as a valve's metering opening differs from the one
//! the resting step had. A machine holding its pose to weigh, or holding its boom
//! up against the stop, rests this way for seconds.
//!
//! Nothing is approximated: a skipped stage would have returned what it returned
//! the step before, and the trajectory is the same bit for bit (tested against the
//! same steps taken whole). Anything that changes the plant from outside
//! (`Plant::pile_mut`, a reset) ends the rest.

use crate::command::{Command, Gear};

/// The bits of everything a physics step reads of the state, the valves apart
/// (`State::rest_inputs` lists them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Inputs([u64; 13]);

impl Inputs {
    #[inline]
    pub fn new(values: [f64; 13]) -> Self {
        Inputs(values.map(f64::to_bits))
    }
}

/// A step that left the state as it found it, and what it was taken with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Rest {
    command: [u64; 5],
    /// Whether its bucket touched no floor (so a free-air step may span).
    pub free_air: bool,
    /// Its metering openings, boom and bucket.
    openings: [u64; 2],
}

impl Rest {
    /// Whether a step under `cmd` is one this rest holds for.
    #[inline]
    pub fn under(&self, cmd: &Command) -> bool {
        self.command == command_bits(cmd)
    }

    /// Whether the valves' metering openings are still the resting step's.
    #[inline]
    pub fn holds(&self, openings: [f64; 2]) -> bool {
        self.openings == openings.map(f64::to_bits)
    }
}

/// Where the state stands towards resting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) enum Resting {
    /// Moving (or changed from outside).
    #[default]
    No,
    /// The last step moved nothing; it left these inputs.
    Candidate(Inputs),
    /// At rest in these inputs: for steps of one physics step, and for free-air
    /// steps spanning several (a call's last steps may not fill a span), each under
    /// the command and openings it was found with.
    Yes { inputs: Inputs, rests: [Option<Rest>; 2] },
}

/// What a step taken whole tells the rest: the command and span it was taken with,
/// its openings, whether the bucket touched no floor, and whether it may have moved
/// anything (a cylinder or the machine in motion, the bucket in the pile, bodies
/// simulated, the episode ended).
pub(crate) struct Taken<'a> {
    pub cmd: &'a Command,
    pub span: u64,
    pub openings: [f64; 2],
    pub free_air: bool,
    pub moving: bool,
}

impl Resting {
    /// After a step taken whole that left the inputs `now`: at rest once a step that
    /// moved nothing leaves the inputs the step before it left; a resting state
    /// found unchanged by a step of another span or other openings rests for it too.
    #[inline]
    pub fn after(self, t: Taken<'_>, now: impl FnOnce() -> Inputs) -> Resting {
        if t.moving {
            return Resting::No;
        }
        let now = now();
        let rest = Rest { command: command_bits(t.cmd), free_air: t.free_air, openings: t.openings.map(f64::to_bits) };
        let slot = usize::from(t.span > 1);
        let mut rests = match self {
            Resting::Candidate(before) if before == now => [None, None],
            Resting::Yes { inputs, rests } if inputs == now && rests.iter().flatten().all(|r| r.command == rest.command) => rests,
            _ => return Resting::Candidate(now),
        };
        rests[slot] = Some(rest);
        Resting::Yes { inputs: now, rests }
    }

    /// The rest for a step of `span` physics steps, if the state rests; `span_of`
    /// gives the span from whether the bucket touches no floor.
    #[inline]
    pub fn for_step(&self, span_of: impl FnOnce(bool) -> u64) -> Option<(Rest, u64)> {
        let Resting::Yes { rests, .. } = self else { return None };
        let free_air = rests.iter().flatten().next()?.free_air;
        let span = span_of(free_air);
        rests[usize::from(span > 1)].map(|r| (r, span))
    }
}

/// The command's bits (-0.0 and 0.0 differ: a valve's direction is a sign).
fn command_bits(cmd: &Command) -> [u64; 5] {
    let gear = match cmd.gear {
        Gear::Reverse => 0,
        Gear::Neutral => 1,
        Gear::Forward(n) => 2 + n as u64,
    };
    [cmd.boom.to_bits(), cmd.bucket.to_bits(), cmd.throttle.to_bits(), cmd.brake.to_bits(), gear]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(x: f64) -> Inputs {
        let mut v = [0.0; 13];
        v[0] = x;
        Inputs::new(v)
    }

    fn taken(cmd: &Command, span: u64, moving: bool) -> Taken<'_> {
        Taken { cmd, span, openings: [0.0, 0.25], free_air: true, moving }
    }

    #[test]
    fn a_state_rests_only_once_a_still_step_leaves_it_as_the_step_before_did() {
        let hold = Command { throttle: 1.0, ..Default::default() };
        let first = Resting::No.after(taken(&hold, 1, false), || inputs(1.0));
        assert_eq!(first, Resting::Candidate(inputs(1.0)));
        // Still, but something changed (a spill, a relaxing contact): not yet.
        let changed = first.after(taken(&hold, 1, false), || inputs(1.5));
        assert_eq!(changed, Resting::Candidate(inputs(1.5)));
        let resting = changed.after(taken(&hold, 1, false), || inputs(1.5));
        assert!(matches!(resting, Resting::Yes { .. }));
        assert_eq!(resting.for_step(|_| 1).map(|(_, span)| span), Some(1));
        // No rest recorded yet for a free-air step of 4; a still one of 4 adds it.
        assert_eq!(resting.for_step(|_| 4), None);
        let both = resting.after(taken(&hold, 4, false), || inputs(1.5));
        assert!(both.for_step(|_| 4).is_some() && both.for_step(|_| 1).is_some());
        // Moving, another command, or -0.0 for 0.0 ends it.
        assert_eq!(both.after(taken(&hold, 1, true), || inputs(1.5)), Resting::No);
        let boom = Command { boom: 0.5, ..hold };
        assert_eq!(both.after(taken(&boom, 1, false), || inputs(1.5)), Resting::Candidate(inputs(1.5)));
        let (rest, _) = both.for_step(|_| 1).unwrap();
        assert!(rest.under(&hold) && !rest.under(&Command { bucket: -0.0, ..hold }));
        assert!(rest.holds([0.0, 0.25]) && !rest.holds([-0.0, 0.25]));
    }
}
