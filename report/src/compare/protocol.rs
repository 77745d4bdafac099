//! Evaluation protocol v1: which seeds a comparison uses, how many digs, and the
//! score, fixed so that two results under "protocol v1" can be put side by side.
//!
//! - Evaluation seeds: 1,000,000 to 1,000,099 (100 digs) for every env and
//!   every built-in machine; the reset seed of each dig, on both sides (common random
//!   numbers: the same pile, floor, start and sensor noise for both).
//! - Training: reset seeds below 1,000,000. Autoreset derives later episodes' seeds
//!   by hashing (64-bit), which meets the 100 evaluation seeds with probability
//!   about 5e-18 per episode.
//! - Metrics per dig: success (a weighed load), the failure and its mechanism, td
//!   (entry to breakout), Wd, Md weighed and true, the time in the dig (entry to
//!   breakout, or to the failure), valve saturation (fraction of dig time the bucket
//!   command is at a stop).
//! - Score [t/s]: weighed payload over all digs (a failure loads 0) divided by the
//!   time in the dig over all digs: what a tuner maximises.
//! - Statistics: paired by seed; 95 % percentile-bootstrap intervals over seeds
//!   (10,000 resamples, a fixed resampling seed, so a report is reproducible byte
//!   for byte); td, Wd and Md over the seeds where both sides succeeded.

/// The protocol's version, cited as "protocol v1".
pub const PROTOCOL_VERSION: u32 = 1;

/// The first evaluation seed.
pub const FIRST_EVALUATION_SEED: u64 = 1_000_000;

/// Digs in a protocol evaluation.
pub const EVALUATION_DIGS: u64 = 100;

/// Reset seeds below this are for training.
pub const TRAINING_SEEDS_BELOW: u64 = FIRST_EVALUATION_SEED;

/// Bootstrap resamples.
pub const BOOTSTRAP_RESAMPLES: usize = 10_000;

/// The seed of the bootstrap's resampling streams (one stream per metric).
pub const RESAMPLING_SEED: u64 = 0x0010_ade7_c0a1;

/// Confidence level of every interval.
pub const CONFIDENCE: f64 = 0.95;

/// The protocol's evaluation seeds, or the first `digs` of them.
pub fn evaluation_seeds(digs: u64) -> Vec<u64> {
    (0..digs).map(|i| FIRST_EVALUATION_SEED + i).collect()
}

/// The protocol as JSON, for clients in other languages (`loader-gym protocol`).
pub fn protocol_json() -> String {
    format!(
        "{{\"version\": {PROTOCOL_VERSION}, \"first_evaluation_seed\": {FIRST_EVALUATION_SEED}, \"evaluation_digs\": {EVALUATION_DIGS}, \
         \"training_seeds_below\": {TRAINING_SEEDS_BELOW}, \"bootstrap_resamples\": {BOOTSTRAP_RESAMPLES}, \"confidence\": {CONFIDENCE}}}"
    )
}
