//! Roots of an increasing function on a bracket, for the supply's pressure: the
//! Illinois variant of regula falsi from the bracket alone (`bracketed`), and
//! Newton's method from a guess with the function's slope, kept inside the bracket
//! (`newton`). Both stop with the root known to under 1 Pa (pressures here are
//! 1e5-1e7 Pa); they find the same root to that tolerance, not the same bits.

/// Bracket width below which both stop [Pa].
const BRACKET_PA: f64 = 1.0;

/// Newton step below which `newton` stops [Pa]: its steps shrink quadratically, so
/// the next one would move the pressure by far less than this.
const STEP_PA: f64 = 0.01;

/// Root of an increasing `f` on [lo, hi] by the Illinois variant of regula falsi:
/// superlinear, bracketed, so it cannot leave the interval. Stops when the bracket
/// is narrower than 1 Pa. `hi` comes with its value, which the caller has already
/// evaluated. About ten evaluations from a bracket of 20 MPa.
pub fn bracketed(mut lo: f64, (mut hi, mut f_hi): (f64, f64), f: impl Fn(f64) -> f64) -> f64 {
    let mut f_lo = f(lo);
    if f_lo >= 0.0 {
        return lo;
    }
    if f_hi <= 0.0 {
        return hi;
    }
    let mut side = 0;
    for _ in 0..40 {
        let x = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
        let fx = f(x);
        if fx > 0.0 {
            hi = x;
            f_hi = fx;
            if side == 1 {
                f_lo *= 0.5;
            }
            side = 1;
        } else {
            lo = x;
            f_lo = fx;
            if side == -1 {
                f_hi *= 0.5;
            }
            side = -1;
        }
        if hi - lo < BRACKET_PA || fx == 0.0 {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// Root of an increasing `f` on [lo, hi], where `f(hi) > 0`, by Newton's method from
/// `guess` (the midpoint when the guess is not inside the bracket). `f` gives its
/// value and its slope. Each evaluation narrows the bracket; a Newton step that
/// would leave it (a kink, where a cylinder starts moving, or an infinite or zero
/// slope) bisects instead. Stops when a step is under 0.01 Pa or the bracket under
/// 1 Pa. From the last step's pressure, about two evaluations.
pub fn newton(lo: f64, hi: f64, guess: f64, f: impl Fn(f64) -> (f64, f64)) -> f64 {
    let x = if guess > lo && guess < hi { guess } else { 0.5 * (lo + hi) };
    newton_from(lo, hi, x, f(x), f)
}

/// `newton` from `x` strictly inside [lo, hi], whose value and slope `at_x` the
/// caller has already evaluated: the same trials and the same root, bit for bit.
pub fn newton_from(mut lo: f64, mut hi: f64, mut x: f64, at_x: (f64, f64), f: impl Fn(f64) -> (f64, f64)) -> f64 {
    let mut below = false;
    for trial in 0..60 {
        let (fx, slope) = if trial == 0 { at_x } else { f(x) };
        if fx > 0.0 {
            hi = x;
        } else if fx < 0.0 {
            lo = x;
            below = true;
        } else {
            return x;
        }
        let step = fx / slope;
        let mut next = x - step;
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        } else if step.abs() < STEP_PA {
            return next;
        }
        if hi - lo < BRACKET_PA {
            break;
        }
        x = next;
    }
    // Every trial above the root down to the bracket's low end: the root is there
    // if the function is not below zero at it.
    if !below && f(lo).0 >= 0.0 {
        return lo;
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An open-centre-like balance: two orifice flows that start at their own
    /// pressures (kinks) and a bypass, less the pump's flow; value and slope.
    fn balance(p: f64, starts: [f64; 2], pump: f64) -> (f64, f64) {
        let mut q = 1e-5 * (p - 3e5).max(0.0).sqrt() - pump;
        let mut dq = 0.5e-5 / (p - 3e5).max(0.0).sqrt();
        for s in starts {
            if p > s {
                q += 4e-6 * (p - s).sqrt();
                dq += 2e-6 / (p - s).sqrt();
            }
        }
        (q, dq)
    }

    #[test]
    fn newton_and_the_bracketed_search_find_the_same_root_to_a_pascal() {
        let (lo, hi) = (3e5, 21e6);
        let mut n = 0;
        for starts in [[4e5, 9e6], [1.2e7, 1.25e7], [2.2e7, 2.2e7], [5e6, 20.9e6]] {
            for pump in [1e-3, 1e-2, 2e-2, 3e-2, 5e-2] {
                let f_hi = balance(hi, starts, pump).0;
                if f_hi <= 0.0 {
                    continue;
                }
                let b = bracketed(lo, (hi, f_hi), |p| balance(p, starts, pump).0);
                for guess in [0.0, lo, 1e6, b - 3e5, b - 1.0, b, b + 40.0, 1.5e7, hi, f64::NAN] {
                    let x = newton(lo, hi, guess, |p| balance(p, starts, pump));
                    assert!((x - b).abs() < BRACKET_PA, "starts {starts:?} pump {pump} guess {guess}: {x} against {b}");
                    n += 1;
                }
            }
        }
        assert!(n > 100, "{n} cases");
    }

    #[test]
    fn newton_returns_the_low_end_when_the_function_is_not_below_zero_there() {
        // No pump flow: the balance is zero or above from the tank pressure up.
        let x = newton(3e5, 21e6, 1e7, |p| balance(p, [4e5, 9e6], 0.0));
        assert_eq!(x, 3e5);
        assert_eq!(bracketed(3e5, (21e6, 1.0), |p| balance(p, [4e5, 9e6], 0.0).0), 3e5);
    }
}
