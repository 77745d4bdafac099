//! Fragment jams: a rock wedged between the lip and the pile's force chains holds
//! the curl until it breaks. Where the lip meets one (sites spaced along its path,
//! from the seed), the curl resistance gains the fragment's point-load strength
//! (ISRM 1985: `P = Is(50) (D / 50 mm)^-0.45 D^2`, lognormal about it for shape and
//! contact); under the sustained load the rock's strength decays by static fatigue
//! (subcritical crack growth) with `creep_time_s`, so a bucket held at its relief
//! curls on once the jam is weaker than the cylinder; curling a few fragment sizes
//! past the site clears it. Jams only block the curl: the thrust is not resisted.

use serde::{Deserialize, Serialize};

use crate::check;
use crate::error::ParamError;
use crate::math;
use crate::rng::Rng;

/// Diameter of the point-load test's reference core [m] (ISRM 1985).
const REFERENCE_DIAMETER_M: f64 = 0.05;

/// How fragments jam the curl.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JamParams {
    /// Mean lip travel through the material between fragments that wedge [m].
    pub spacing_m: f64,
    /// Point-load strength index of the rock, size-corrected to 50 mm [Pa].
    pub point_load_index_pa: f64,
    /// Standard deviation of the log of a jam's strength about a mean fragment's
    /// point-load strength (shape, contact, how many fragments share the chain) [-].
    pub strength_log_sd: f64,
    /// Time constant of the jam's strength decay under load (static fatigue) [s].
    pub creep_time_s: f64,
    /// Curl travel past the site, in fragment sizes, that clears a jam [-].
    pub release_sizes: f64,
}

impl JamParams {
    /// The point-load strength of a fragment of size `d` [N].
    pub fn fragment_strength_n(&self, d: f64) -> f64 {
        self.point_load_index_pa * math::powf(d / REFERENCE_DIAMETER_M, -0.45) * d * d
    }

    /// Checks every field; `prefix` is the dotted path (e.g. `pile.jam`).
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let p = |f: &str| check::path(prefix, f);
        check::range(&p("spacing_m"), self.spacing_m, 0.01, 100.0)?;
        check::range(&p("point_load_index_pa"), self.point_load_index_pa, 0.0, 2e7)?;
        check::range(&p("strength_log_sd"), self.strength_log_sd, 0.0, 2.0)?;
        check::range(&p("creep_time_s"), self.creep_time_s, 0.01, 600.0)?;
        check::range(&p("release_sizes"), self.release_sizes, 0.1, 10.0)?;
        Ok(())
    }
}

/// One episode's jams: where the next site is and the one holding the lip, if any.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Jams {
    rng: Rng,
    /// Path length at which the lip meets the next site [m].
    next_site_m: f64,
    /// Strength of the jam holding the lip when it formed (0: none) [N].
    strength_n: f64,
    /// Time the jam has held [s].
    age_s: f64,
    /// Curl travel since it formed [m].
    curled_m: f64,
}

impl Jams {
    /// No jams yet; `rng` draws the sites and strengths.
    pub fn new(rng: Rng) -> Self {
        Jams { rng, next_site_m: f64::INFINITY, strength_n: 0.0, age_s: 0.0, curled_m: 0.0 }
    }

    /// Draws the first site (from path 0).
    pub fn reset(&mut self, rng: Rng, p: &JamParams) {
        *self = Jams::new(rng);
        self.next_site_m = self.gap(p);
    }

    fn gap(&mut self, p: &JamParams) -> f64 {
        -p.spacing_m * math::ln(1.0 - self.rng.uniform())
    }

    /// The jam's resistance to curl at the lip now [N] (0 without one).
    #[inline]
    pub fn resistance_n(&self, p: &JamParams) -> f64 {
        if self.strength_n > 0.0 { self.strength_n * math::exp(-self.age_s / p.creep_time_s) } else { 0.0 }
    }

    /// Advances over one step in the material: the lip's path reached `path_m`, it
    /// curled `curl_m`, over `dt_s`; fragments of size `fragment_m`.
    pub fn advance(&mut self, p: &JamParams, path_m: f64, curl_m: f64, dt_s: f64, fragment_m: f64) {
        if self.strength_n > 0.0 {
            self.age_s += dt_s;
            self.curled_m += curl_m;
            if self.curled_m > p.release_sizes * fragment_m {
                self.clear(p, path_m);
            }
        } else if path_m >= self.next_site_m {
            let sd = p.strength_log_sd;
            self.strength_n = p.fragment_strength_n(fragment_m) * math::exp(sd * self.rng.normal() - 0.5 * sd * sd);
            self.age_s = 0.0;
            self.curled_m = 0.0;
        }
    }

    /// The lip left the material: a jam holding it falls away.
    pub fn leave(&mut self, p: &JamParams, path_m: f64) {
        if self.strength_n > 0.0 {
            self.clear(p, path_m);
        }
    }

    /// The jam gives way at path `path_m`; the next site lies a gap on.
    fn clear(&mut self, p: &JamParams, path_m: f64) {
        self.strength_n = 0.0;
        self.next_site_m = path_m + self.gap(p);
    }

    /// True while a jam holds the lip.
    #[cfg(test)]
    fn holding(&self) -> bool {
        self.strength_n > 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> JamParams {
        JamParams { spacing_m: 0.5, point_load_index_pa: 4e6, strength_log_sd: 0.0, creep_time_s: 4.0, release_sizes: 1.0 }
    }

    #[test]
    fn point_load_strength_of_a_50_mm_fragment_is_the_index_times_its_area() {
        let p = params();
        assert!((p.fragment_strength_n(0.05) - 4e6 * 0.0025).abs() < 1e-6);
        // Larger fragments: stronger, by less than their area (the size effect).
        assert!(p.fragment_strength_n(0.2) < 4e6 * 0.04);
        assert!(p.fragment_strength_n(0.2) > 4e6 * 0.0025 * 16f64.powf(0.5));
    }

    #[test]
    fn a_held_jam_decays_by_fatigue_and_clears_once_curled_past() {
        let p = params();
        let mut j = Jams::new(Rng::new(1));
        j.reset(Rng::new(1), &p);
        let site = j.next_site_m;
        j.advance(&p, site - 1e-6, 0.0, 0.01, 0.05);
        assert!(!j.holding());
        j.advance(&p, site, 0.0, 0.01, 0.05);
        let s0 = j.resistance_n(&p);
        assert!((s0 - p.fragment_strength_n(0.05)).abs() < 1e-9);
        // Held 4 s without curling: e^-1 of its strength.
        for _ in 0..400 {
            j.advance(&p, site, 0.0, 0.01, 0.05);
        }
        assert!((j.resistance_n(&p) / s0 - (-1f64).exp()).abs() < 1e-9);
        // Curled one fragment past: gone, the next site further along the path.
        j.advance(&p, site + 0.03, 0.03, 0.01, 0.05);
        assert!(j.holding());
        j.advance(&p, site + 0.06, 0.021, 0.01, 0.05);
        assert!(!j.holding());
        assert_eq!(j.resistance_n(&p), 0.0);
        assert!(j.next_site_m > site + 0.06);
    }
}
