//! How much of the material in front of the bucket crosses its opening in a step.
//! `LipArc` (every published revision): the opening's part in the material, `h`,
//! advances with the lip along the floor and with the lip's whole curl arc. `Sweep`:
//! the flux through the moving opening, the segment from the lip up to `h` across the
//! floor. The step's motion is rigid, so each point of that segment moves by a
//! displacement linear along it; material enters where the segment moves into the
//! pile (along the floor direction) and none where it backs away. Curling about the
//! bucket's pivot moves the lip forward by its depth below the pivot times the
//! angle and the opening's upper part backwards, so a curl takes in `b^2 dtheta / 2`
//! per metre of width (`b` the lip's depth below the pivot, across the floor),
//! about a quarter of what the whole arc at the lip gives.

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use super::Sweep;

/// The intake rule of the reduced pile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Intake {
    /// The opening advances with the lip along the floor and with its curl arc.
    #[default]
    LipArc,
    /// The flux through the moving opening.
    Sweep,
}

impl Intake {
    /// True for the published rule (left out of a serialized pile).
    pub fn is_lip_arc(&self) -> bool {
        *self == Intake::LipArc
    }

    /// How far the opening's lowest `h` metres moved into the material over the step,
    /// on average over them [m].
    #[inline]
    pub fn advance_m(self, sweep: &Sweep, h: f64) -> f64 {
        let moved = sweep.lip_to - sweep.lip_from;
        match self {
            Intake::LipArc => moved.dot(&sweep.floor_dir).max(0.0) + sweep.curl_arc_m,
            Intake::Sweep => {
                let n = sweep.floor_dir;
                let across = |f: Vector2<f64>| Vector2::new(-f.y, f.x);
                let at_lip = moved.dot(&n);
                let at_top = (moved + h * (across(n) - across(sweep.floor_dir_from))).dot(&n);
                positive_mean(at_lip, at_top)
            }
        }
    }

    /// Volume that crosses the opening's lowest `h` metres over the step and stays,
    /// `efficiency` of it [m^3] (the published rule's arithmetic, to the bit).
    #[inline]
    pub fn volume_m3(self, sweep: &Sweep, h: f64, efficiency: f64) -> f64 {
        efficiency * sweep.width_m * h * self.advance_m(sweep, h)
    }
}

/// Mean over [0, 1] of max(0, a + (b - a) t).
#[inline]
fn positive_mean(a: f64, b: f64) -> f64 {
    let (hi, lo) = if a >= b { (a, b) } else { (b, a) };
    if lo >= 0.0 {
        0.5 * (a + b)
    } else if hi <= 0.0 {
        0.0
    } else {
        hi * hi / (2.0 * (hi - lo))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sweep(lip_from: Vector2<f64>, lip_to: Vector2<f64>, from: f64, to: f64, arc: f64) -> Sweep {
        Sweep {
            lip_from,
            lip_to,
            floor_dir: Vector2::new(to.cos(), to.sin()),
            floor_dir_from: Vector2::new(from.cos(), from.sin()),
            curl_arc_m: arc,
            width_m: 1.0,
            opening_height_m: 0.5,
            room_m3: 1.0,
            dt_s: 0.01,
        }
    }

    #[test]
    fn pushing_straight_in_takes_the_opening_times_the_advance_either_way() {
        let s = sweep(Vector2::new(0.0, 0.1), Vector2::new(0.02, 0.1), 0.0, 0.0, 0.0);
        assert!((Intake::Sweep.volume_m3(&s, 0.3, 1.0) - 0.3 * 0.02).abs() < 1e-12);
        assert!((Intake::LipArc.volume_m3(&s, 0.3, 1.0) - 0.3 * 0.02).abs() < 1e-12);
        // Backing out takes nothing in.
        let back = sweep(Vector2::new(0.02, 0.1), Vector2::new(0.0, 0.1), 0.0, 0.0, 0.0);
        assert_eq!(Intake::Sweep.volume_m3(&back, 0.3, 1.0), 0.0);
    }

    #[test]
    fn a_curl_about_the_pivot_takes_in_half_the_square_of_the_lips_depth_below_it() {
        // Pivot at the origin, lip 0.5 m ahead and b = 0.3 m below it, floor level;
        // curl back by 0.01 rad (the lip turns about the pivot).
        let (b, dtheta): (f64, f64) = (0.3, 0.01);
        let lip = Vector2::new(0.5, -b);
        let (c, s) = (dtheta.cos(), dtheta.sin());
        let turned = Vector2::new(c * lip.x - s * lip.y, s * lip.x + c * lip.y);
        let arc = dtheta * lip.norm();
        let sw = sweep(lip, turned, 0.0, dtheta, arc);
        let got = Intake::Sweep.volume_m3(&sw, 0.4, 1.0);
        assert!((got - b * b * dtheta / 2.0).abs() < 0.02 * b * b * dtheta / 2.0, "{got}");
        // The lip's whole arc over the opening: several times more.
        assert!(Intake::LipArc.volume_m3(&sw, 0.4, 1.0) > 3.0 * got);
    }

    #[test]
    fn the_positive_mean_of_a_line_is_its_positive_part() {
        assert_eq!(positive_mean(1.0, 3.0), 2.0);
        assert_eq!(positive_mean(-1.0, -3.0), 0.0);
        assert!((positive_mean(1.0, -1.0) - 0.25).abs() < 1e-15);
        assert!((positive_mean(-1.0, 3.0) - 9.0 / 8.0).abs() < 1e-15);
    }
}
