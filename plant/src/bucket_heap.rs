//! The most a bucket holds at a pitch, from its geometry: the cross-section (floor,
//! a back leaning rearwards, a top plate), filled up to the heap its contents stand
//! at, less the heap's ends, which slope down over the side plates.
//!
//! Bucket frame: the lip at the origin, the floor along -x to the heel, z up from the
//! floor. A pitch turns the section about the lip, positive curled back (lip up). The
//! heap's free surface can rise from each rim (the lip, the top plate's front edge)
//! no steeper than the angle of repose, `z <= z_rim + tan(phi) |x - x_rim|` for both
//! rims: the roof over the opening. Every vertical slice holds from the wall under it
//! up to the lower of that roof and the wall over it; a slice whose underside is the
//! open side holds nothing (its material falls out). The heap above the opening
//! ends in hips over the side plates at the same slope, which take
//! `(4/3) A_heap h / tan(phi)` off the prism (`A_heap` the heap's cross-section above
//! the opening, `h` its height there).
//!
//! SAE J742's heaped rating is the same construction at a 2:1 slope with the opening
//! level; `BucketProfile::rated` finds the top plate's length that gives the
//! machine's rated heaped capacity, so the geometry and the spec sheet agree.

use serde::{Deserialize, Serialize};

use crate::check;
use crate::error::ParamError;
use crate::math;

/// Slices per section [-]: 1 mm on the R520S's 0.7 m, 3 mm on the ST14's 1.9 m.
const SLICES: usize = 600;
/// SAE J742's heap slope (2:1) [-].
const SAE_SLOPE: f64 = 0.5;
/// The table of held volume by pitch: from, to, step [rad].
const TABLE_FROM_RAD: f64 = -1.6;
const TABLE_STEP_RAD: f64 = 0.01;
const TABLE_LEN: usize = 341;

/// The bucket's cross-section beyond its floor (the floor is the linkage's lip to
/// heel, the back's height the opening's).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BucketProfile {
    /// How far behind the heel the top of the back plate lies [m].
    pub back_lean_m: f64,
    /// Length of the top plate (spill guard), from the top of the back towards the
    /// lip [m].
    pub top_length_m: f64,
}

/// A section's corners: lip, heel, top of the back, front edge of the top plate [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Section {
    points: [[f64; 2]; 4],
}

impl Section {
    /// The section of a floor `floor_length_m` long with a back `height_m` tall.
    pub fn new(floor_length_m: f64, height_m: f64, p: &BucketProfile) -> Self {
        let rear = -floor_length_m - p.back_lean_m;
        Section { points: [[0.0, 0.0], [-floor_length_m, 0.0], [rear, height_m], [rear + p.top_length_m, height_m]] }
    }

    /// The corners at `pitch` (turned about the lip).
    fn turned(&self, pitch: f64) -> [[f64; 2]; 4] {
        let (s, c) = math::sin_cos(pitch);
        self.points.map(|[x, z]| [c * x - s * z, s * x + c * z])
    }

    /// Volume held over `width_m` at `pitch` with the heap at `slope` (tan of its
    /// angle) [m^3].
    pub fn held(&self, width_m: f64, pitch: f64, slope: f64) -> f64 {
        let p = self.turned(pitch);
        let (lip, front) = (p[0], p[3]);
        let roof = |x: f64| (lip[1] + slope * (x - lip[0]).abs()).min(front[1] + slope * (x - front[0]).abs());
        // The opening, front edge to lip, is edge 3 -> 0; the walls are edges 0-1, 1-2, 2-3.
        let lo = p.iter().map(|q| q[0]).fold(f64::INFINITY, f64::min);
        let hi = p.iter().map(|q| q[0]).fold(f64::NEG_INFINITY, f64::max);
        let dx = (hi - lo) / SLICES as f64;
        let (mut area, mut heap_area, mut heap_height) = (0.0, 0.0, 0.0f64);
        for i in 0..SLICES {
            let x = lo + (i as f64 + 0.5) * dx;
            // Where the vertical at x crosses the section's edges: (height, is the opening).
            let mut hits: [(f64, bool); 4] = [(0.0, false); 4];
            let mut n = 0;
            for e in 0..4 {
                let (a, b) = (p[e], p[(e + 1) % 4]);
                if (a[0] <= x) != (b[0] <= x) && n < 4 {
                    let t = (x - a[0]) / (b[0] - a[0]);
                    hits[n] = (a[1] + t * (b[1] - a[1]), e == 3);
                    n += 1;
                }
            }
            if n < 2 {
                continue;
            }
            let (mut bottom, mut top) = (hits[0], hits[1]);
            if bottom.0 > top.0 {
                std::mem::swap(&mut bottom, &mut top);
            }
            if bottom.1 {
                continue;
            }
            let r = roof(x);
            let ceiling = if top.1 { r } else { r.min(top.0) };
            area += (ceiling - bottom.0).max(0.0) * dx;
            if top.1 {
                let above = (r - top.0.max(bottom.0)).max(0.0);
                heap_area += above * dx;
                heap_height = heap_height.max(above);
            }
        }
        let ends = if slope > 0.0 { 4.0 / 3.0 * heap_area * heap_height / slope } else { 0.0 };
        (width_m * area - ends).max(0.0)
    }

    /// The SAE J742 heaped volume over `width_m`: the opening level, a 2:1 heap [m^3].
    pub fn sae_heaped(&self, width_m: f64) -> f64 {
        let [lip, front] = [self.points[0], self.points[3]];
        self.held(width_m, -math::atan2(front[1] - lip[1], front[0] - lip[0]) + std::f64::consts::PI, SAE_SLOPE)
    }
}

impl BucketProfile {
    /// The profile with this back lean whose SAE heaped volume over `width_m` is
    /// `heaped_m3`, for a floor `floor_length_m` long and a back `height_m` tall; None
    /// when no top plate between none and a full box gives it.
    pub fn rated(floor_length_m: f64, height_m: f64, width_m: f64, back_lean_m: f64, heaped_m3: f64) -> Option<Self> {
        let with = |top: f64| BucketProfile { back_lean_m, top_length_m: top };
        let volume = |top: f64| Section::new(floor_length_m, height_m, &with(top)).sae_heaped(width_m);
        let (mut a, mut b) = (0.0, floor_length_m + back_lean_m);
        if !(volume(a) <= heaped_m3 && heaped_m3 <= volume(b)) {
            return None;
        }
        for _ in 0..60 {
            let m = 0.5 * (a + b);
            if volume(m) < heaped_m3 { a = m } else { b = m }
        }
        Some(with(0.5 * (a + b)))
    }

    /// Checks ranges against the floor it stands on.
    pub fn validate(&self, prefix: &str, floor_length_m: f64) -> Result<(), ParamError> {
        check::range(&check::path(prefix, "back_lean_m"), self.back_lean_m, 0.0, 2.0 * floor_length_m)?;
        check::range(&check::path(prefix, "top_length_m"), self.top_length_m, 0.0, floor_length_m + self.back_lean_m)
    }
}

/// The held volume by pitch, tabulated once per plant [m^3].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct HeapTable {
    values: [f64; TABLE_LEN],
}

impl HeapTable {
    /// The table of a section over `width_m` with the heap at `repose_rad`.
    pub fn new(section: &Section, width_m: f64, repose_rad: f64) -> Self {
        let slope = math::tan(repose_rad);
        let mut values = [0.0; TABLE_LEN];
        for (i, v) in values.iter_mut().enumerate() {
            *v = section.held(width_m, TABLE_FROM_RAD + i as f64 * TABLE_STEP_RAD, slope);
        }
        HeapTable { values }
    }

    /// The held volume at `pitch`, interpolated (held at the table's ends) [m^3].
    #[inline]
    pub fn at(&self, pitch: f64) -> f64 {
        let s = ((pitch - TABLE_FROM_RAD) / TABLE_STEP_RAD).clamp(0.0, (TABLE_LEN - 1) as f64);
        let i = (s as usize).min(TABLE_LEN - 2);
        let f = s - i as f64;
        self.values[i] * (1.0 - f) + self.values[i + 1] * f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r520s() -> Section {
        let p = BucketProfile::rated(0.65, 0.55, 1.7, 0.1, 0.5).expect("a profile for 0.5 m3");
        Section::new(0.65, 0.55, &p)
    }

    #[test]
    fn a_box_holds_its_struck_volume_with_no_heap_level() {
        // A box 1 m deep and 1 m tall, 2 m wide (its opening faces forward, above the
        // lip), curled back 90 deg so the opening is level, no heap (slope 0): 2 m3;
        // facing forward it holds nothing without a heap.
        let s = Section::new(1.0, 1.0, &BucketProfile { back_lean_m: 0.0, top_length_m: 1.0 });
        let v = s.held(2.0, std::f64::consts::FRAC_PI_2, 0.0);
        assert_eq!(s.held(2.0, 0.0, 0.0), 0.0);
        assert!((v - 2.0).abs() < 1e-9, "{v}");
        // With a 2:1 heap: a triangle 1 m wide, 0.25 m tall over the opening (0.125 m2 x
        // 2 m) less the hips (4/3 x 0.125 x 0.25 / 0.5): 2.25 - 0.0833.
        let h = s.sae_heaped(2.0);
        assert!((h - (2.25 - 4.0 / 3.0 * 0.125 * 0.25 / 0.5)).abs() < 2e-3, "{h}");
    }

    #[test]
    fn the_rated_profile_gives_the_rating_and_holds_more_curled_and_steeper() {
        let s = r520s();
        assert!((s.sae_heaped(1.7) - 0.5).abs() < 1e-9);
        let slope = 37f64.to_radians().tan();
        let level = s.held(1.7, 0.0, slope);
        let curled = s.held(1.7, 0.7, slope);
        let dumped = s.held(1.7, -1.2, slope);
        assert!(curled > level && level > dumped, "{curled} {level} {dumped}");
        // Blasted rock at 37 deg heaps above the 2:1 rating when curled.
        assert!(curled > 0.5 && curled < 0.75, "{curled}");
        assert!(s.held(1.7, 0.7, 0.3) < curled);
    }

    #[test]
    fn the_table_interpolates_the_section() {
        let s = r520s();
        let t = HeapTable::new(&s, 1.7, 37f64.to_radians());
        let slope = 37f64.to_radians().tan();
        for pitch in [-0.9, -0.2, 0.0, 0.3, 0.61, 1.0] {
            let exact = s.held(1.7, pitch, slope);
            assert!((t.at(pitch) - exact).abs() < 2e-3 * exact.max(0.01), "{pitch}: {} vs {exact}", t.at(pitch));
        }
    }

    #[test]
    fn no_profile_gives_a_rating_past_a_full_box() {
        assert!(BucketProfile::rated(0.65, 0.55, 1.7, 0.0, 2.0).is_none());
    }
}
