//! One dig as an animation: a simulator run to its end with a frame drawn every
//! `frame_period_s` of simulated time, played back `speed` times faster than real.

use std::io::Write;

use loader_gym_controllers::Policy;
use loader_gym_episode::{Episode, EpisodeOptions, Simulator, run_watched};

use crate::animation::Animation;
use crate::scene::{Size, draw};

/// How a dig is filmed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Filming {
    /// Frame size.
    pub size: Size,
    /// Simulated time between frames [s].
    pub frame_period_s: f64,
    /// Playback speed over real time [-].
    pub speed: f64,
}

impl Default for Filming {
    fn default() -> Self {
        Filming { size: Size::DEFAULT, frame_period_s: 0.1, speed: 1.0 }
    }
}

/// Runs the dig from `seed` on `sim` and writes it to `out` as an animated GIF;
/// returns the episode and the number of frames.
pub fn film_dig<P: Policy, W: Write>(
    sim: &mut Simulator<P>,
    seed: u64,
    opts: &EpisodeOptions,
    filming: Filming,
    out: W,
) -> Result<(Episode, usize), gif::EncodingError> {
    let mut gif = Animation::new(out, filming.size.width, filming.size.height)?;
    let delay = filming.frame_period_s / filming.speed;
    let mut next = 0.0;
    let mut frames = 0;
    let mut error = None;
    let episode = run_watched(sim, seed, opts, |s| {
        if error.is_none() && s.time() + 1e-9 >= next {
            next += filming.frame_period_s;
            match gif.push(&draw(&s.plant().view(), filming.size), delay) {
                Ok(()) => frames += 1,
                Err(e) => error = Some(e),
            }
        }
    });
    if let Some(e) = error {
        return Err(e);
    }
    // The last picture stays a second.
    gif.push(&draw(&sim.plant().view(), filming.size), 1.0)?;
    Ok((episode, frames + 1))
}
