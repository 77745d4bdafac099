//! The plant's transcendental functions: the platform's (`f64::exp` and kin, which
//! call the C library, whose code glibc picks by CPU, so another CPU or libc may
//! round the last bit otherwise) or a portable pure-Rust implementation (the `libm`
//! crate, a port of musl's: the same bits on every platform). `PlantParams::math`
//! chooses; every published revision uses the platform's. The choice holds on the
//! thread while a `Plant` builds, resets or steps, and while a caller holds
//! `MathLib::select`'s scope (a policy drawing normals from the plant's `Rng`), so
//! plants of either kind share threads. `sqrt` stays the IEEE operation (correctly rounded anywhere)
//! and `powi` repeated multiplication. The rigid-fragment piles' rapier3d keeps its
//! own math.

use std::cell::Cell;

use serde::{Deserialize, Serialize};

/// Which implementation of the transcendental functions a plant uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MathLib {
    /// The platform's C library (every published revision).
    #[default]
    Platform,
    /// The `libm` crate: the same bits on every CPU and libc.
    Portable,
}

impl MathLib {
    /// True for the platform's (left out of serialized parameters).
    pub fn is_platform(&self) -> bool {
        *self == MathLib::Platform
    }

    /// Names in plant TOMLs, in variant order.
    pub const NAMES: [&'static str; 2] = ["platform", "portable"];

    /// The choice a name gives, if any.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "platform" => Some(MathLib::Platform),
            "portable" => Some(MathLib::Portable),
            _ => None,
        }
    }

    /// Makes this the thread's choice until the returned scope drops.
    #[inline]
    pub fn select(self) -> MathScope {
        MathScope(PORTABLE.with(|p| p.replace(self == MathLib::Portable)))
    }
}

thread_local! {
    static PORTABLE: Cell<bool> = const { Cell::new(false) };
}

/// The thread's choice while it lives; the one before is restored when it drops.
#[must_use = "the choice ends when the scope drops"]
pub struct MathScope(bool);

impl Drop for MathScope {
    #[inline]
    fn drop(&mut self) {
        PORTABLE.with(|p| p.set(self.0));
    }
}

#[inline]
fn portable() -> bool {
    PORTABLE.with(|p| p.get())
}

macro_rules! unary {
    ($($(#[$doc:meta])* $name:ident),* $(,)?) => {$(
        $(#[$doc])*
        #[inline]
        pub fn $name(x: f64) -> f64 {
            if portable() { libm::$name(x) } else { x.$name() }
        }
    )*};
}

unary!(
    /// e^x.
    exp,
    /// Sine [rad].
    sin,
    /// Cosine [rad].
    cos,
    /// Tangent [rad].
    tan,
    /// Arccosine [rad].
    acos,
);

/// Natural logarithm.
#[inline]
pub fn ln(x: f64) -> f64 {
    if portable() { libm::log(x) } else { x.ln() }
}

/// `x` to the power `y`.
#[inline]
pub fn powf(x: f64, y: f64) -> f64 {
    if portable() { libm::pow(x, y) } else { x.powf(y) }
}

/// Four-quadrant arctangent of `y / x` [rad].
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    if portable() { libm::atan2(y, x) } else { y.atan2(x) }
}

/// sqrt(x^2 + y^2) without overflow.
#[inline]
pub fn hypot(x: f64, y: f64) -> f64 {
    if portable() { libm::hypot(x, y) } else { x.hypot(y) }
}

/// (sin x, cos x).
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if portable() { libm::sincos(x) } else { x.sin_cos() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_choice_holds_while_selected_and_is_restored_after() {
        assert!(!portable());
        {
            let _p = MathLib::Portable.select();
            assert!(portable());
            {
                let _q = MathLib::Platform.select();
                assert!(!portable());
            }
            assert!(portable());
        }
        assert!(!portable());
    }

    #[test]
    fn both_agree_to_rounding_and_the_portable_one_is_libm() {
        let xs = [-3.7, -0.5, 1e-9, 0.3, 1.0, 2.5, 40.0];
        for x in xs {
            let platform = exp(x);
            let _p = MathLib::Portable.select();
            assert_eq!(exp(x).to_bits(), libm::exp(x).to_bits());
            assert!((exp(x) - platform).abs() <= 2.0 * f64::EPSILON * platform.abs());
            assert_eq!(sin_cos(x), (libm::sin(x), libm::cos(x)));
        }
    }
}
