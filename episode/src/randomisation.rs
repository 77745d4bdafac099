//! Domain randomisation of an episode's start and pile: each source a range, drawn
//! uniformly from its own random stream of the episode seed (a point range is the
//! value itself, with no draw).

use loader_gym_plant::{InitialParams, PileVariation, Rng, streams};

/// The ranges an episode's start and pile are drawn from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Randomisation {
    /// Distance from the lip to the pile's toe at the start [m].
    pub lip_to_toe_range_m: (f64, f64),
    /// Multiplier of every pile resistance [-].
    pub resistance_scale_range: (f64, f64),
    /// Multiplier of the rock density [-].
    pub density_scale_range: (f64, f64),
}

impl Randomisation {
    /// No randomisation: the start `lip_to_toe_m` from the toe, the pile as its preset.
    pub fn none(lip_to_toe_m: f64) -> Self {
        Randomisation {
            lip_to_toe_range_m: (lip_to_toe_m, lip_to_toe_m),
            resistance_scale_range: (1.0, 1.0),
            density_scale_range: (1.0, 1.0),
        }
    }

    /// This episode's start (from `initial`, with the drawn distance) and pile variation.
    pub fn draw(&self, seed: u64, initial: &InitialParams) -> (InitialParams, PileVariation) {
        let draw = |(lo, hi): (f64, f64), label: u64| if hi > lo { Rng::stream(seed, label).range(lo, hi) } else { lo };
        let start = InitialParams { lip_to_toe_m: draw(self.lip_to_toe_range_m, streams::START_DISTANCE), ..initial.clone() };
        let variation = PileVariation {
            resistance_scale: draw(self.resistance_scale_range, streams::RESISTANCE_SCALE),
            density_scale: draw(self.density_scale_range, streams::DENSITY_SCALE),
        };
        (start, variation)
    }
}
