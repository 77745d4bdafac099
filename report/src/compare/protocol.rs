//! The evaluation protocols: which seeds a comparison uses, how many digs, and the
//! score, fixed so that two results under the same protocol can be put side by side
//! (`docs/protocol.md` says why v2).
//!
//! Both: evaluation seeds 1,000,000 to 1,000,099 (100 digs) for every env and machine,
//! the reset seed of each dig on both sides (common random numbers); training below
//! 1,000,000 (autoreset's 64-bit hashed seeds meet the evaluation seeds with
//! probability about 5e-18 per episode); paired 95 % percentile-bootstrap intervals
//! over seeds (10,000 resamples, a fixed resampling seed: a report is reproducible
//! byte for byte); td, Wd and Md over the seeds where both sides succeeded.
//!
//! v2 (the default) scores productivity [t/h]: weighed payload over all attempts per
//! hour of their time, each charged its time in the dig and the machine's `Cycle`
//! overhead, a failed one its re-approach besides. Beside it: fill factor, success
//! with Wilson and Newcombe score intervals, payload sd and CV, work per tonne
//! (sensed, physical), wheel slip, the triple. v1 scores payload per second of dig
//! [t/s] (it ranks fast light digging first); kept, bit for bit, by name.

use loader_gym_plant::{MachineParams, PileParams};

/// The latest protocol's version.
pub const PROTOCOL_VERSION: u32 = 2;

/// The versions a comparison may run under.
pub const PROTOCOL_VERSIONS: [u32; 2] = [1, 2];

/// A machine's cycle around its dig, what protocol v2 charges each attempt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cycle {
    /// The rest of a loading cycle after the dig: carry, dump, return, position [s].
    pub overhead_s: f64,
    /// What a failed attempt costs besides: backing out and approaching again [s].
    pub reapproach_s: f64,
}

impl Cycle {
    /// The protocol's cycle of a built-in machine. Estimates:
    /// - `r520s`, a compact loader short-loading a truck (the V-pattern: reverse,
    ///   turn, dump, return, over about 10 m each way at 1.5-2 m/s, about 5 s to
    ///   dump): 30 s; a re-approach, reversing about 5 m and driving in again, 10 s.
    /// - `st14`, an LHD's load-haul-dump cycle over a 150 m one-way haul at about
    ///   10 km/h loaded and 12 km/h empty (100 s), dumping and turning (20 s): 120 s;
    ///   a re-approach, reversing off the muck pile and driving in again, 20 s.
    pub fn of_machine(machine: &str) -> Option<Cycle> {
        match machine {
            "r520s" => Some(Cycle { overhead_s: 30.0, reapproach_s: 10.0 }),
            "st14" => Some(Cycle { overhead_s: 120.0, reapproach_s: 20.0 }),
            _ => None,
        }
    }
}

/// A protocol, with what it needs to score.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Protocol {
    /// Protocol v1: payload per second of dig time.
    V1,
    /// Protocol v2: productivity over the cycle.
    V2 {
        /// The cycle each attempt is charged.
        cycle: Cycle,
        /// The bucket's rated load: heaped capacity at the pile's bulk density [kg].
        rated_payload_kg: f64,
    },
}

impl Protocol {
    /// Protocol `version` for a machine dug on a pile; `cycle_s` overrides the
    /// machine's cycle overhead (a site's own). Errors name the field (`--protocol`,
    /// `--cycle-s`) and the allowed values.
    pub fn of(version: u32, machine: &MachineParams, pile: &PileParams, cycle_s: Option<f64>) -> Result<Protocol, String> {
        match version {
            1 if cycle_s.is_some() => Err("--cycle-s: protocol v1 charges no cycle; allowed with --protocol 2".into()),
            1 => Ok(Protocol::V1),
            2 => {
                let cycle = match (Cycle::of_machine(&machine.name), cycle_s) {
                    (_, Some(c)) if !(c.is_finite() && (0.0..=3600.0).contains(&c)) => {
                        return Err(format!("--cycle-s {c}: allowed 0 to 3600 s"));
                    }
                    (own, Some(c)) => Cycle { overhead_s: c, reapproach_s: own.map_or(0.0, |o| o.reapproach_s) },
                    (Some(own), None) => own,
                    (None, None) => {
                        return Err(format!("--cycle-s: machine {} has no protocol cycle; give its cycle overhead in s", machine.name));
                    }
                };
                let rated_payload_kg = machine.bucket.heaped_volume_m3 * pile.nominal_bulk_density();
                Ok(Protocol::V2 { cycle, rated_payload_kg })
            }
            v => Err(unknown_version(v)),
        }
    }

    /// Its version number.
    pub fn version(&self) -> u32 {
        match self {
            Protocol::V1 => 1,
            Protocol::V2 { .. } => 2,
        }
    }
}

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

/// The error for a version no protocol has, naming `--protocol` and the versions.
pub fn unknown_version(v: u32) -> String {
    format!("--protocol {v}: allowed {}", PROTOCOL_VERSIONS.map(|v| v.to_string()).join(", "))
}

/// A protocol version as JSON, for clients in other languages (`loader-gym
/// protocol`); v2 with each built-in machine's cycle.
pub fn protocol_json(version: u32) -> String {
    let common = format!(
        "\"first_evaluation_seed\": {FIRST_EVALUATION_SEED}, \"evaluation_digs\": {EVALUATION_DIGS}, \
         \"training_seeds_below\": {TRAINING_SEEDS_BELOW}, \"bootstrap_resamples\": {BOOTSTRAP_RESAMPLES}, \"confidence\": {CONFIDENCE}"
    );
    if version == 1 {
        return format!("{{\"version\": 1, {common}}}");
    }
    let cycles: Vec<String> = ["r520s", "st14"]
        .iter()
        .filter_map(|m| {
            Cycle::of_machine(m).map(|c| format!("\"{m}\": {{\"overhead_s\": {}, \"reapproach_s\": {}}}", c.overhead_s, c.reapproach_s))
        })
        .collect();
    format!("{{\"version\": 2, {common}, \"score\": \"productivity_t_per_h\", \"cycles\": {{{}}}}}", cycles.join(", "))
}
