//! The fine fraction of a multiscale pile as a continuum: the height of the
//! material's surface on a grid over the pile's footprint (one value per cell, the
//! material below it at the pile's bulk density). The bucket scoops it (the band its
//! opening sweeps through ahead of the lip leaves the grid into the bucket, and what
//! stood above settles), and it flows: wherever the surface between two neighbouring
//! cells is steeper than the angle of repose, material moves downhill until it is
//! not (an avalanche rule, mass conserving), so the face ahead of the lip runs into
//! the dent the bucket made.
//! The rigid fragments rest on this surface through rapier height fields built
//! from it (`surface.rs`).
//!
//! Frame: the pile frame, x from the toe into the pile, y across, z up.

/// Largest share of a neighbour pair's excess height moved per relaxation sweep [-]:
/// half of it would level the pair exactly; less keeps the sweep order from biasing
/// the flow.
const MAX_SHARE: f64 = 0.4;

/// A height field of the continuum's surface.
#[derive(Debug, Clone, PartialEq)]
pub struct Continuum {
    /// x of the first column of cell centres [m].
    x0: f64,
    /// y of the first row of cell centres [m].
    y0: f64,
    /// Cell side [m].
    cell: f64,
    nx: usize,
    ny: usize,
    /// Surface heights above the floor, row-major (`iy * nx + ix`) [m].
    h: Vec<f64>,
    /// Steepest stable rise between neighbouring cell centres, tan of the angle of
    /// repose [-].
    repose_slope: f64,
}

/// A wedge of continuum: the surface rises at `face_slope` from x = `toe_m` to
/// `height_m` and stays there to `back_m`, over cells of side `cell_m` from `front_m`
/// to `back_m` and across `width_m` (centred on y = 0); material steeper than
/// `repose_slope` between cells flows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wedge {
    /// Front edge of the grid [m].
    pub front_m: f64,
    /// Back edge of the grid [m].
    pub back_m: f64,
    /// Width across [m].
    pub width_m: f64,
    /// Cell side [m].
    pub cell_m: f64,
    /// Where the face meets the floor [m].
    pub toe_m: f64,
    /// Rise of the face per metre [-].
    pub face_slope: f64,
    /// Height of the flat top [m].
    pub height_m: f64,
    /// tan of the angle of repose [-].
    pub repose_slope: f64,
}

impl Continuum {
    /// The continuum of a wedge.
    pub fn wedge(w: &Wedge) -> Self {
        let Wedge { front_m, back_m, width_m, cell_m, toe_m, face_slope, height_m, repose_slope } = *w;
        let nx = (((back_m - front_m) / cell_m).round() as usize).max(2);
        let ny = ((width_m / cell_m).round() as usize).max(2);
        let x0 = front_m + 0.5 * cell_m;
        let y0 = -0.5 * ny as f64 * cell_m + 0.5 * cell_m;
        let mut h = vec![0.0; nx * ny];
        for iy in 0..ny {
            for ix in 0..nx {
                let x = x0 + ix as f64 * cell_m;
                h[iy * nx + ix] = ((x - toe_m) * face_slope).clamp(0.0, height_m);
            }
        }
        Continuum { x0, y0, cell: cell_m, nx, ny, h, repose_slope }
    }

    /// Cell side [m].
    pub fn cell_m(&self) -> f64 {
        self.cell
    }

    /// Bulk volume of the continuum [m^3].
    pub fn volume_m3(&self) -> f64 {
        self.h.iter().sum::<f64>() * self.cell * self.cell
    }

    fn column(&self, x: f64) -> usize {
        (((x - self.x0) / self.cell).round().max(0.0) as usize).min(self.nx - 1)
    }

    fn row(&self, y: f64) -> usize {
        (((y - self.y0) / self.cell).round().max(0.0) as usize).min(self.ny - 1)
    }

    /// Surface height at the cell holding (x, y) [m].
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        self.h[self.row(y) * self.nx + self.column(x)]
    }

    /// Mean surface height over the cells of column x within `half_width_m` of the
    /// centre line [m].
    pub fn mean_height(&self, x: f64, half_width_m: f64) -> f64 {
        let ix = self.column(x);
        let rows = self.rows_within(half_width_m);
        let n = rows.len().max(1) as f64;
        rows.map(|iy| self.h[iy * self.nx + ix]).sum::<f64>() / n
    }

    fn rows_within(&self, half_width_m: f64) -> std::ops::Range<usize> {
        let lo = self.row(-half_width_m + 0.5 * self.cell);
        let hi = self.row(half_width_m - 0.5 * self.cell);
        lo..hi + 1
    }

    /// Scoops material into the bucket: the opening, from the lip at (`x_m`,
    /// `lip_z_m`) up `slab_m`, sweeps through the column ahead of the lip, which loses
    /// `fraction` of its material in that band (the distance the lip swept over the
    /// cell's side) across `half_width_m`, up to `room_m3`; what stood above the band
    /// settles down by as much (a height field has no overhangs). Returns the bulk
    /// volume scooped [m^3].
    pub fn scoop(&mut self, x_m: f64, lip_z_m: f64, slab_m: f64, half_width_m: f64, fraction: f64, room_m3: f64) -> f64 {
        if room_m3 <= 0.0 || fraction <= 0.0 {
            return 0.0;
        }
        let ix = self.column(x_m + 0.5 * self.cell);
        let rows = self.rows_within(half_width_m);
        let cut = |h: f64| fraction.min(1.0) * (h - lip_z_m).clamp(0.0, slab_m);
        let total = rows.clone().map(|iy| cut(self.h[iy * self.nx + ix])).sum::<f64>() * self.cell * self.cell;
        let share = if total > room_m3 { room_m3 / total } else { 1.0 };
        for iy in rows {
            let i = iy * self.nx + ix;
            self.h[i] -= share * cut(self.h[i]);
        }
        total * share
    }

    /// Lets material flow downhill between neighbouring cells whose columns lie from
    /// x `from_m` to `to_m`, `sweeps` times, each moving `share` (at most 0.4) of every
    /// pair's height above the angle of repose; returns true if anything moved.
    pub fn relax(&mut self, from_m: f64, to_m: f64, sweeps: usize, share: f64) -> bool {
        let (c0, c1) = (self.column(from_m), self.column(to_m));
        let share = share.clamp(0.0, MAX_SHARE);
        let limit = self.repose_slope * self.cell;
        let mut moved = false;
        for _ in 0..sweeps {
            for iy in 0..self.ny {
                for ix in c0..=c1 {
                    let i = iy * self.nx + ix;
                    if ix < c1 {
                        moved |= self.level(i, i + 1, limit, share);
                    }
                    if iy + 1 < self.ny {
                        moved |= self.level(i, i + self.nx, limit, share);
                    }
                }
            }
        }
        moved
    }

    fn level(&mut self, i: usize, j: usize, limit: f64, share: f64) -> bool {
        let d = self.h[i] - self.h[j];
        if d.abs() <= limit * (1.0 + 1e-9) {
            return false;
        }
        let m = share * (d.abs() - limit);
        let (hi, lo) = if d > 0.0 { (i, j) } else { (j, i) };
        self.h[hi] -= m;
        self.h[lo] += m;
        true
    }

    /// The surface as a grid: the first cell centre (x, y) [m], the cell side [m], the
    /// cells along x and y, and the heights, x fastest [m].
    pub fn grid(&self) -> ([f64; 2], f64, [usize; 2], &[f64]) {
        ([self.x0, self.y0], self.cell, [self.nx, self.ny], &self.h)
    }

    /// The first and last cell centres: (x first, y first, x last, y last) [m].
    pub fn extent(&self) -> (f64, f64, f64, f64) {
        let (nx, ny) = ((self.nx - 1) as f64, (self.ny - 1) as f64);
        (self.x0, self.y0, self.x0 + nx * self.cell, self.y0 + ny * self.cell)
    }
}

/// A wedge for tests: 7 m long from x = -1 m, 4 m wide, 0.1 m cells, its face from
/// x = 0 at rise 0.84 to a 3 m top, the angle of repose at rise 0.9.
#[cfg(test)]
pub(crate) fn test_wedge() -> Continuum {
    Continuum::wedge(&Wedge {
        front_m: -1.0,
        back_m: 6.0,
        width_m: 4.0,
        cell_m: 0.1,
        toe_m: 0.0,
        face_slope: 0.84,
        height_m: 3.0,
        repose_slope: 0.9,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wedge() -> Continuum {
        test_wedge()
    }

    #[test]
    fn the_built_wedge_is_at_rest_and_holds_its_volume() {
        let mut c = wedge();
        let v = c.volume_m3();
        // Section: 0.5 * 3 * 3/0.84 + 3 * (6 - 3/0.84), times 4 m wide.
        let expect = (0.5 * 3.0 * 3.0 / 0.84 + 3.0 * (6.0 - 3.0 / 0.84)) * 4.0;
        assert!((v - expect).abs() < 0.02 * expect, "{v} vs {expect}");
        assert!(!c.relax(-1.0, 6.0, 3, 0.4), "a face below the angle of repose flowed");
    }

    #[test]
    fn a_scoop_takes_the_band_the_opening_sweeps_and_the_face_slumps_into_it() {
        let mut c = wedge();
        let v0 = c.volume_m3();
        // The lip 0.2 m up at x = 3 (surface 2.52 m), a 1 m opening, 2 m wide, swept
        // over the whole cell: 0.1 m x 1 m x 2 m.
        let taken = c.scoop(3.0, 0.2, 1.0, 1.0, 1.0, 100.0);
        assert!((taken - 0.2).abs() < 0.01, "{taken}");
        assert!((c.volume_m3() + taken - v0).abs() < 1e-9 * v0);
        // With less room, only that much leaves.
        let mut d = wedge();
        assert!((d.scoop(3.0, 0.2, 1.0, 1.0, 1.0, 0.05) - 0.05).abs() < 1e-12);
        // The dent is steeper than the angle of repose: its sides run into it.
        let (dent, v1) = (c.height_at(3.0, 0.0), c.volume_m3());
        assert!(c.relax(0.0, 5.0, 20, 0.4));
        assert!((c.volume_m3() - v1).abs() < 1e-9 * v1, "relaxation changed the volume");
        assert!(c.height_at(3.0, 0.0) > dent, "{} vs {dent}", c.height_at(3.0, 0.0));
    }
}
