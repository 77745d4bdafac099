//! Domain randomisation of an episode's start and plant: each knob a range, drawn
//! uniformly from its own random stream of the episode seed (a point range is the
//! value itself, with no draw). The variability sources (`Variation::SOURCES`) are
//! multipliers of the study's estimated spreads: `[1, 1]` is the study's plant,
//! `[0, 0]` turns a source off, `[0.5, 2]` randomises how variable it is.

use loader_gym_plant::{InitialParams, Rng, Variation, streams};

/// Number of variability sources.
const SOURCES: usize = Variation::SOURCES.len();

/// The ranges an episode's start and plant are drawn from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Randomisation {
    /// Distance from the lip to the pile's toe at the start [m].
    pub lip_to_toe_range_m: (f64, f64),
    /// Multiplier of every pile resistance [-].
    pub resistance_scale_range: (f64, f64),
    /// Multiplier of the rock density [-].
    pub density_scale_range: (f64, f64),
    /// Multipliers of the variability sources, in `Variation::SOURCES` order [-].
    pub sources: [(f64, f64); SOURCES],
}

impl Randomisation {
    /// The study's plant: start `lip_to_toe_m` from the toe, the pile as its preset,
    /// every variability source at the study's estimate.
    pub fn study(lip_to_toe_m: f64) -> Self {
        Randomisation {
            lip_to_toe_range_m: (lip_to_toe_m, lip_to_toe_m),
            resistance_scale_range: (1.0, 1.0),
            density_scale_range: (1.0, 1.0),
            sources: [(1.0, 1.0); SOURCES],
        }
    }

    /// Every variability source off (the nominal plant, for debugging).
    pub fn nominal(lip_to_toe_m: f64) -> Self {
        Randomisation { sources: [(0.0, 0.0); SOURCES], ..Self::study(lip_to_toe_m) }
    }

    /// This episode's start (from `initial`, with the drawn distance) and variation.
    pub fn draw(&self, seed: u64, initial: &InitialParams) -> (InitialParams, Variation) {
        let draw = |(lo, hi): (f64, f64), label: u64| if hi > lo { Rng::stream(seed, label).range(lo, hi) } else { lo };
        let start = InitialParams { lip_to_toe_m: draw(self.lip_to_toe_range_m, streams::START_DISTANCE), ..initial.clone() };
        let s: [f64; SOURCES] = std::array::from_fn(|i| draw(self.sources[i], streams::VARIABILITY + i as u64));
        let variation = Variation {
            resistance_scale: draw(self.resistance_scale_range, streams::RESISTANCE_SCALE),
            density_scale: draw(self.density_scale_range, streams::DENSITY_SCALE),
            entry: s[0],
            floor: s[1],
            face: s[2],
            spillage: s[3],
            heterogeneity: s[4],
            sensors: s[5],
        };
        (start, variation)
    }
}
