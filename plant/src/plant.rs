//! The plant: a machine and a pile, stepped with commands, read through sensors.
//!
//! `Plant::step` holds a command for a duration in whole physics steps
//! (`substep.rs`, the step's table of contents). Parameters are shared (`Arc`) and
//! never change; reset rebuilds the state (`state.rs`) from them and a seed, so it is
//! cheap and deterministic.

use std::sync::Arc;

use crate::command::Command;
use crate::error::{CommandError, EndReason, ParamError, StepError};
use crate::pile::{AnyPile, MultiscalePile, Pile, PileModel, ReducedPile, RockPile};
use crate::plant_params::{InitialParams, PlantParams};
use crate::sensors::Readings;
use crate::state::{Derived, State, initial_state};
use crate::truth::Truth;
use crate::variation::Variation;

/// A loader and a pile (the model `PlantParams::pile_model` names).
#[derive(Debug, Clone)]
pub struct Plant {
    pub(crate) params: Arc<PlantParams>,
    pub(crate) derived: Derived,
    pub(crate) pile: AnyPile,
    pub(crate) state: State,
    /// Whether steps at rest skip what cannot change (`rest`; on unless turned off).
    pub(crate) rest: bool,
}

impl Plant {
    /// A plant with the pile model its parameters name, validated, reset to `seed`.
    /// The first rock-pile plant of a process pours its piles (seconds); later ones
    /// clone the shared snapshots.
    pub fn new(params: PlantParams, seed: u64) -> Result<Self, ParamError> {
        Self::from_shared(Arc::new(params), seed)
    }

    /// Like `new`, sharing parameters already validated elsewhere or not yet.
    pub fn from_shared(params: Arc<PlantParams>, seed: u64) -> Result<Self, ParamError> {
        params.validate()?;
        let _math = params.math.select();
        let pile_params = Arc::new(params.pile.clone());
        let pile = match params.pile_model {
            PileModel::Reduced => AnyPile::Reduced(ReducedPile::new(pile_params, seed, params.machine.bucket.heaped_volume_m3)),
            PileModel::Rocks => AnyPile::Rocks(Box::new(RockPile::new(
                pile_params,
                Arc::new(params.rocks.clone()),
                params.rock_bucket(),
                params.dt_s,
                seed,
            ))),
            PileModel::Multiscale => AnyPile::Multiscale(Box::new(MultiscalePile::new(
                pile_params,
                Arc::new(params.rocks.clone()),
                Arc::new(params.multiscale.clone()),
                params.rock_bucket(),
                params.dt_s,
                seed,
                params.machine.bucket.heaped_volume_m3,
            ))),
        };
        Ok(Self::with_pile(params, pile, seed))
    }

    /// A plant with a given pile; `params` must be valid.
    fn with_pile(params: Arc<PlantParams>, mut pile: AnyPile, seed: u64) -> Self {
        pile.reset(seed, params.machine.bucket.heaped_volume_m3, &Variation::default());
        let state = initial_state(&params, &params.initial, &pile, seed, &Variation::default());
        Plant { derived: Derived::new(&params), params, pile, state, rest: true }
    }

    /// Starts a new episode from `seed`: new pile, new noise, machine at the start.
    pub fn reset(&mut self, seed: u64) {
        let initial = self.params.initial.clone();
        self.reset_with(seed, &initial);
    }

    /// Like `reset`, from another start (domain randomisation of the start);
    /// extensions are held to the strokes and the distance to [0, 50] m.
    pub fn reset_with(&mut self, seed: u64, initial: &InitialParams) {
        self.reset_varied(seed, initial, &Variation::default());
    }

    /// Like `reset_with`, with the pile's parameters scaled for this episode.
    pub fn reset_varied(&mut self, seed: u64, initial: &InitialParams, variation: &Variation) {
        let _math = self.params.math.select();
        self.pile.reset(seed, self.params.machine.bucket.heaped_volume_m3, variation);
        self.state = initial_state(&self.params, initial, &self.pile, seed, variation);
    }

    /// The parameters.
    pub fn params(&self) -> &PlantParams {
        &self.params
    }

    /// The parameters, shared.
    pub fn shared_params(&self) -> &Arc<PlantParams> {
        &self.params
    }

    /// What the sensors read now.
    pub fn readings(&self) -> &Readings {
        &self.state.readings
    }

    /// Ground truth now.
    pub fn truth(&self) -> &Truth {
        &self.state.truth
    }

    /// The pile.
    pub fn pile(&self) -> &AnyPile {
        &self.pile
    }

    /// The pile, mutably (to advance or inspect a simulated pile between steps).
    pub fn pile_mut(&mut self) -> &mut AnyPile {
        // Whatever is done to the pile, the state no longer rests on it.
        self.state.resting = crate::rest::Resting::No;
        &mut self.pile
    }

    /// Turns steps at rest on (the default) or off, for comparing against every step
    /// taken whole: the trajectory is the same either way, bit for bit.
    pub fn set_rest(&mut self, on: bool) {
        self.rest = on;
        self.state.resting = crate::rest::Resting::No;
    }

    /// Physics steps taken at rest since the reset (`rest`: the steps that found
    /// everything as the step before left it, and only advanced time, valves and
    /// sensors).
    pub fn rest_steps(&self) -> u64 {
        self.state.rest_steps
    }

    /// Steps taken whole since the reset: every step that was not a step at rest, a
    /// free-air step spanning several physics steps counted once. What a simulated
    /// second costs is about this count times a whole step's cost.
    pub fn whole_steps(&self) -> u64 {
        self.state.whole_steps
    }

    /// Why the episode ended, if it has.
    pub fn ended(&self) -> Option<EndReason> {
        self.state.ended
    }

    /// Simulated time since reset [s].
    pub fn time(&self) -> f64 {
        self.state.time
    }

    /// Holds `command` for `duration_s` and returns the sensor readings at the end.
    /// Time advances in whole physics steps; the part of `duration_s` that does not
    /// fill a step is carried to the next call, so a 0.099 s control period on a 2 ms
    /// step averages 0.099 s. An invalid command or duration is refused with the state
    /// unchanged; a diverging state ends the episode.
    pub fn step(&mut self, command: &Command, duration_s: f64) -> Result<&Readings, StepError> {
        if let Some(reason) = self.state.ended {
            return Err(StepError::Ended(reason));
        }
        command.validate(self.params.machine.drivetrain.forward_gears.len())?;
        if !(duration_s.is_finite() && duration_s > 0.0 && duration_s <= 60.0) {
            return Err(StepError::Command(CommandError {
                field: "duration_s",
                value: format!("{duration_s}"),
                allowed: "a finite number in (0, 60]".into(),
            }));
        }
        let _math = self.params.math.select();
        let wanted = duration_s + self.state.time_debt;
        let n = (wanted / self.params.dt_s).round().max(0.0) as u64;
        self.state.time_debt = wanted - n as f64 * self.params.dt_s;
        let mut done = 0;
        while done < n {
            // A free-air step only where it fits in whole: the time advanced is the same.
            done += self.substep(command, n - done);
            if self.state.ended.is_some() {
                break;
            }
        }
        self.state.read_sensors(&self.params.machine);
        Ok(&self.state.readings)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{machine_preset, pile_preset};

    #[test]
    fn a_non_finite_state_ends_the_episode_with_a_reason() {
        let params = PlantParams::new(machine_preset("r520s").unwrap(), pile_preset("queens_limestone").unwrap());
        let mut plant = Plant::new(params, 1).unwrap();
        plant.step(&Command::default(), 0.1).unwrap();
        // Corrupt the state as a numerical blow-up would.
        plant.state.speed = f64::NAN;
        plant.step(&Command::default(), 0.1).unwrap();
        assert_eq!(plant.ended(), Some(EndReason::NonFinite));
        let err = plant.step(&Command::default(), 0.1).unwrap_err();
        assert_eq!(err, StepError::Ended(EndReason::NonFinite));
        assert!(err.to_string().contains("non-finite") && err.to_string().contains("reset"), "{err}");
        plant.reset(1);
        assert!(plant.step(&Command::default(), 0.1).is_ok());
    }
}
