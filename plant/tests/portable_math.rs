//! Portable math (`PlantParams::math = portable`): a scripted dig's whole trace is
//! pinned by a hash that holds on every CPU and libc (the published revisions' pins
//! in `tests/revisions.rs` hold only on the platform they were recorded on), with
//! the variability on (pile heterogeneity, sensor noise, floor, jams), so every
//! transcendental the reduced plant calls is in it. The platform's math gives the
//! same dig to rounding.

mod common;

use loader_gym_plant::{MathLib, PlantParams, Variation, jam_preset};

fn dig(machine: &str, pile: &str, math: MathLib) -> common::Dig {
    let mut p: PlantParams = common::params(machine, pile);
    p.pile.jam = jam_preset(pile);
    p.math = math;
    common::saturated_dig_varied(p, 7, if machine == "r520s" { 0.5 } else { 0.0 }, &Variation::STUDY)
}

/// FNV-1a over the bits of every traced value and the summary.
fn hash(d: &common::Dig) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for v in d.trace.iter().chain([d.dig_time_s, d.payload_kg, d.peak_boom_force, d.weighed_kg].iter()) {
        for b in v.to_bits().to_le_bytes() {
            h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

#[test]
fn a_portable_dig_is_the_same_bits_everywhere() {
    for (machine, pile, pin) in
        [("r520s", "queens_limestone", 3637035189473763380u64), ("st14", "drift165_granite", 2699880061640980343u64)]
    {
        let portable = dig(machine, pile, MathLib::Portable);
        assert!(portable.payload_kg > 100.0 && portable.dig_time_s > 0.5, "{machine}: {:?}", (portable.dig_time_s, portable.payload_kg));
        assert_eq!(hash(&portable), pin, "{machine}: the portable dig's hash moved");
        // Deterministic, and the platform's math digs the same dig to rounding.
        assert_eq!(hash(&dig(machine, pile, MathLib::Portable)), pin);
        let platform = dig(machine, pile, MathLib::Platform);
        assert!((platform.payload_kg - portable.payload_kg).abs() < 0.01 * portable.payload_kg, "{machine}");
        assert!((platform.dig_time_s - portable.dig_time_s).abs() < 0.1, "{machine}");
    }
}
