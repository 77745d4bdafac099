//! Intervals for success rates that hold at 0 % and 100 %, where a percentile
//! bootstrap collapses to a point: Wilson's score interval for one proportion
//! (Wilson 1927), and for the difference of two proportions measured on the same
//! seeds Newcombe's hybrid score interval for paired data (Newcombe 1998, "Improved
//! confidence intervals for the difference between binomial proportions based on
//! paired data", Statistics in Medicine 17, method 10), which combines the two Wilson
//! intervals with the pairs' correlation.

/// The normal quantile of a two-sided 95 % interval.
const Z95: f64 = 1.959_963_984_540_054;

/// Wilson's 95 % score interval for `k` successes in `n` trials, as fractions; (0, 1)
/// for no trials.
pub fn wilson(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = Z95 * Z95;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = Z95 / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// Newcombe's 95 % interval for p_a - p_b, the success rates of two sides on the same
/// trials (`a[i]`, `b[i]` the outcomes of trial i), as fractions.
pub fn newcombe_paired(a: &[bool], b: &[bool]) -> (f64, f64) {
    let n = a.len().min(b.len());
    if n == 0 {
        return (-1.0, 1.0);
    }
    let count = |f: &dyn Fn(bool, bool) -> bool| a.iter().zip(b).filter(|(x, y)| f(**x, **y)).count() as f64;
    let (both, only_a, only_b, neither) = (count(&|x, y| x && y), count(&|x, y| x && !y), count(&|x, y| !x && y), count(&|x, y| !x && !y));
    let nf = n as f64;
    let (pa, pb) = ((both + only_a) / nf, (both + only_b) / nf);
    let (la, ua) = wilson((both + only_a) as usize, n);
    let (lb, ub) = wilson((both + only_b) as usize, n);
    // The correlation of the pairs' outcomes, continuity-corrected as Newcombe
    // recommends (a positive cross-product only past N/2 counts); 0 where a margin is
    // empty.
    let margins = (both + only_a) * (only_b + neither) * (both + only_b) * (only_a + neither);
    let cross = both * neither - only_a * only_b;
    let corrected = if cross > nf / 2.0 { cross - nf / 2.0 } else { cross.min(0.0) };
    let phi = if margins > 0.0 { corrected / margins.sqrt() } else { 0.0 };
    let d = pa - pb;
    let lo = d - ((pa - la).powi(2) - 2.0 * phi * (pa - la) * (ub - pb) + (ub - pb).powi(2)).max(0.0).sqrt();
    let hi = d + ((pb - lb).powi(2) - 2.0 * phi * (pb - lb) * (ua - pa) + (ua - pa).powi(2)).max(0.0).sqrt();
    (lo.max(-1.0), hi.min(1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_published_values_and_holds_at_the_ends() {
        // Newcombe 1998 (single proportion) examples: 81/263 -> 0.2553-0.3662;
        // 15/148 -> 0.0624-0.1605; 0/20 -> 0-0.1611; 1/29 -> 0.0061-0.1718.
        for (k, n, lo, hi) in [(81, 263, 0.2553, 0.3662), (15, 148, 0.0624, 0.1605), (0, 20, 0.0, 0.1611), (1, 29, 0.0061, 0.1718)] {
            let (l, h) = wilson(k, n);
            assert!((l - lo).abs() < 1e-4 && (h - hi).abs() < 1e-4, "{k}/{n}: ({l}, {h})");
        }
        // At 100 % the interval still has width: 20/20 -> 0.8389-1.
        let (l, h) = wilson(20, 20);
        assert!((l - 0.8389).abs() < 1e-4 && h == 1.0, "({l}, {h})");
    }

    fn pairs(both: usize, only_a: usize, only_b: usize, neither: usize) -> (Vec<bool>, Vec<bool>) {
        let (mut a, mut b) = (vec![], vec![]);
        for (n, x, y) in [(both, true, true), (only_a, true, false), (only_b, false, true), (neither, false, false)] {
            a.extend(std::iter::repeat_n(x, n));
            b.extend(std::iter::repeat_n(y, n));
        }
        (a, b)
    }

    #[test]
    fn newcombe_is_the_square_and_add_of_the_wilson_intervals_narrowed_by_correlation() {
        // Uncorrelated after the correction (cross-product 1*12 - 1*7 = 5 <= N/2):
        // exactly the square-and-add of the two Wilson intervals.
        let (a, b) = pairs(1, 1, 7, 12);
        let (la, ua) = wilson(2, 21);
        let (lb, ub) = wilson(8, 21);
        let (pa, pb) = (2.0 / 21.0, 8.0 / 21.0);
        let (l, u) = newcombe_paired(&a, &b);
        assert!((l - (pa - pb - ((pa - la).powi(2) + (ub - pb).powi(2)).sqrt())).abs() < 1e-12, "{l}");
        assert!((u - (pa - pb + ((pb - lb).powi(2) + (ua - pa).powi(2)).sqrt())).abs() < 1e-12, "{u}");
        assert!(l < pa - pb && pa - pb < u && u < 0.0, "({l}, {u})");
        // Strongly correlated pairs (the same seeds mostly agree): a narrower interval
        // than the same margins uncorrelated.
        let (a, b) = pairs(59, 6, 16, 80);
        let (l, u) = newcombe_paired(&a, &b);
        let (la, ua) = wilson(65, 161);
        let (lb, ub) = wilson(75, 161);
        let (pa, pb) = (65.0 / 161.0, 75.0 / 161.0);
        let independent = ((pa - la).powi(2) + (ub - pb).powi(2)).sqrt() + ((pb - lb).powi(2) + (ua - pa).powi(2)).sqrt();
        assert!(u - l < 0.6 * independent && l < pa - pb && pa - pb < u, "({l}, {u}) against a width of {independent}");
    }

    #[test]
    fn newcombe_holds_at_0_and_100_percent() {
        // Both sides at 100 % (or 0 %): the difference 0 with an interval of width.
        for x in [true, false] {
            let same = vec![x; 30];
            let (l, u) = newcombe_paired(&same, &same);
            assert!(l < 0.0 && u > 0.0 && u < 0.2 && l > -0.2, "{x}: ({l}, {u})");
        }
        // One side always, the other never: the interval excludes 0.
        let (l, u) = newcombe_paired(&[true; 30], &[false; 30]);
        assert!(l > 0.8 && u == 1.0, "({l}, {u})");
    }
}
