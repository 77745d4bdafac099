//! The plant's random number generator: xoshiro256++ seeded by SplitMix64.
//!
//! Written out here rather than taken from a crate so that a trajectory depends on
//! nothing but this file: the same seed gives the same pile and sensor noise on every
//! platform and every release of every dependency.

use crate::math;

/// xoshiro256++ (Blackman & Vigna, 2019): fast, 256-bit state, passes BigCrush.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rng {
    s: [u64; 4],
    spare: Spare,
}

/// The second normal of the last Box-Muller pair, kept for the next draw (as bits,
/// so the generator stays `Eq`): its value, or the pair's uniforms when it was drawn
/// by `normal_deferred` and not computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Spare {
    Empty,
    Value(u64),
    Pair(u64, u64),
}

/// A standard normal drawn from the stream, its value computed only when asked for
/// (`value`): the same bits as `Rng::normal` would have returned in its place.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Normal {
    /// Computed already.
    Value(f64),
    /// The first (cosine) or the second (sine) normal of the Box-Muller pair of
    /// these uniforms.
    Pair { u1: f64, u2: f64, second: bool },
}

impl Normal {
    /// The normal's value.
    #[inline]
    pub fn value(self) -> f64 {
        match self {
            Normal::Value(v) => v,
            Normal::Pair { u1, u2, second } => {
                let (r, (s, c)) = box_muller(u1, u2);
                if second { r * s } else { r * c }
            }
        }
    }
}

/// The radius and the angle's (sine, cosine) of the Box-Muller transform.
#[inline]
fn box_muller(u1: f64, u2: f64) -> (f64, (f64, f64)) {
    ((-2.0 * math::ln(u1)).sqrt(), math::sin_cos(std::f64::consts::TAU * u2))
}

fn splitmix64(x: &mut u64) -> u64 {
    *x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *x;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl Rng {
    /// A generator whose whole stream is fixed by `seed`.
    pub fn new(seed: u64) -> Self {
        let mut x = seed;
        let s = [splitmix64(&mut x), splitmix64(&mut x), splitmix64(&mut x), splitmix64(&mut x)];
        Rng { s, spare: Spare::Empty }
    }

    /// An independent stream derived from this seed and a stream label, so that
    /// adding a random draw in one subsystem does not shift another's.
    pub fn stream(seed: u64, label: u64) -> Self {
        Rng::new(seed ^ label.wrapping_mul(0xD6E8_FEB8_6659_FD93))
    }

    /// Next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        let result = (self.s[0].wrapping_add(self.s[3])).rotate_left(23).wrapping_add(self.s[0]);
        let t = self.s[1] << 17;
        self.s[2] ^= self.s[0];
        self.s[3] ^= self.s[1];
        self.s[1] ^= self.s[2];
        self.s[0] ^= self.s[3];
        self.s[2] ^= t;
        self.s[3] = self.s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1).
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Standard normal by the Box-Muller transform; the second of each pair is kept
    /// for the next call.
    #[inline]
    pub fn normal(&mut self) -> f64 {
        match std::mem::replace(&mut self.spare, Spare::Empty) {
            Spare::Value(bits) => return f64::from_bits(bits),
            Spare::Pair(u1, u2) => return Normal::Pair { u1: f64::from_bits(u1), u2: f64::from_bits(u2), second: true }.value(),
            Spare::Empty => {}
        }
        let (u1, u2) = self.pair_uniforms();
        let (r, (s, c)) = box_muller(u1, u2);
        self.spare = Spare::Value((r * s).to_bits());
        r * c
    }

    /// The next standard normal, as `normal` would draw it, with its logarithm and
    /// trigonometry left until its value is asked for: the stream advances exactly as
    /// by `normal`, so draws whose values are never read cost only their uniforms.
    #[inline]
    pub fn normal_deferred(&mut self) -> Normal {
        match std::mem::replace(&mut self.spare, Spare::Empty) {
            Spare::Value(bits) => Normal::Value(f64::from_bits(bits)),
            Spare::Pair(u1, u2) => Normal::Pair { u1: f64::from_bits(u1), u2: f64::from_bits(u2), second: true },
            Spare::Empty => {
                let (u1, u2) = self.pair_uniforms();
                self.spare = Spare::Pair(u1.to_bits(), u2.to_bits());
                Normal::Pair { u1, u2, second: false }
            }
        }
    }

    /// The uniforms of a Box-Muller pair: the radius's in (0, 1], the angle's in [0, 1).
    #[inline]
    fn pair_uniforms(&mut self) -> (f64, f64) {
        let u1 = 1.0 - self.uniform();
        (u1, self.uniform())
    }

    /// Poisson-distributed count with mean `lambda` (Knuth's method; `lambda` is small here).
    pub fn poisson(&mut self, lambda: f64) -> u32 {
        let limit = math::exp(-lambda);
        let mut k = 0;
        let mut p = self.uniform();
        while p > limit && k < 1000 {
            k += 1;
            p *= self.uniform();
        }
        k
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_and_different_seed_differs() {
        let a: Vec<u64> = (0..8).scan(Rng::new(7), |r, _| Some(r.next_u64())).collect();
        let b: Vec<u64> = (0..8).scan(Rng::new(7), |r, _| Some(r.next_u64())).collect();
        let c: Vec<u64> = (0..8).scan(Rng::new(8), |r, _| Some(r.next_u64())).collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn deferred_normals_are_the_eager_ones_bit_for_bit() {
        // Deferred and eager draws interleaved as the sensors and a reset mix them:
        // the same values, bit for bit, and the stream in step afterwards.
        let (mut eager, mut lazy) = (Rng::new(7), Rng::new(7));
        let mut deferred = Vec::new();
        for k in 0..1001 {
            let e = eager.normal();
            if k % 7 == 3 {
                assert_eq!(lazy.normal().to_bits(), e.to_bits(), "draw {k}");
            } else {
                deferred.push((k, e, lazy.normal_deferred()));
            }
        }
        // Values asked for late, and some never: the stream does not depend on it.
        for (k, e, d) in deferred.iter().rev().step_by(2) {
            assert_eq!(d.value().to_bits(), e.to_bits(), "draw {k}");
        }
        // The pair's second normal, kept as uniforms, then the stream itself.
        assert_eq!(eager.normal().to_bits(), lazy.normal().to_bits());
        assert_eq!(eager.next_u64(), lazy.next_u64());
    }

    #[test]
    fn normal_has_unit_moments() {
        let mut r = Rng::new(1);
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|_| r.normal()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.02, "var {var}");
    }

    #[test]
    fn poisson_mean_matches_lambda() {
        let mut r = Rng::new(3);
        let n = 50_000;
        let total: u64 = (0..n).map(|_| r.poisson(2.5) as u64).sum();
        let mean = total as f64 / n as f64;
        assert!((mean - 2.5).abs() < 0.05, "mean {mean}");
    }
}
