//! The surface a multiscale pile's fragments rest on: the continuum's height field as
//! fixed rapier height fields in square tiles, with a vertex every `stride` cells (a
//! coarser surface costs fewer triangles per contact). Tiles share their edge
//! vertices and reach a spacing beyond the grid on every side, so the surface runs
//! into the walls with no gap a fragment could fall through.
//!
//! Tiles, because a tile is rebuilt only when the continuum under it changed (a
//! rebuilt collider resets its contacts), and because rapier recycles a resting
//! pair's contacts only while its drift, rotation times extent included, stays
//! under 5 cm, which a whole pile's height field exceeds; each tile's origin sits at
//! its centre for the same reason. One-sided: parry's internal-edge fix drops every
//! contact from a triangle's underside, so the fines hold a fragment up and never
//! press it down (a rigid ceiling over the contents stalled the boom at its relief).
//! parry's height fields are y-up with rows along local z, so each tile is turned a
//! quarter about x and its rows run along -y. Measurements:
//! `docs/perf/2026-12-multiscale-surface.md`.

use std::ops::RangeInclusive;

use rapier3d::prelude::*;

use super::continuum::Continuum;
use crate::pile::rocks::world::{FEET, RockWorld, SURFACE};

/// The tiled surface and what each tile was last built from.
#[derive(Debug, Clone)]
pub struct Surface {
    grid: Grid,
    tiles: Vec<Tile>,
}

/// Where the surface's vertices are.
#[derive(Debug, Clone)]
struct Grid {
    /// x of every vertex column [m].
    xs: Vec<f64>,
    /// y of every vertex row [m].
    ys: Vec<f64>,
}

#[derive(Debug, Clone)]
struct Tile {
    cols: RangeInclusive<usize>,
    rows: RangeInclusive<usize>,
    collider: ColliderHandle,
    /// The heights it was built from, column-major as parry stores them [m].
    heights: Vec<f32>,
}

impl Surface {
    /// Adds the surface of `continuum` to `world`: a vertex every `stride` cells, in
    /// tiles of about `tile_m` a side, with friction `friction` against fragments' feet.
    pub fn build(world: &mut RockWorld, continuum: &Continuum, stride: usize, tile_m: f64, friction: f64) -> Self {
        let s = stride.max(1) as f64 * continuum.cell_m();
        let (x0, y0, x1, y1) = continuum.extent();
        let along = |first: f64, last: f64| -> Vec<f64> {
            let m = ((last - first) / s).ceil() as usize;
            (0..=m + 2).map(|j| first + (j as f64 - 1.0) * s).collect()
        };
        let grid = Grid { xs: along(x0, x1), ys: along(y0, y1) };
        let quads = ((tile_m / s).round() as usize).max(1);
        let spans = |n: usize| -> Vec<RangeInclusive<usize>> { (0..n - 1).step_by(quads).map(|a| a..=(a + quads).min(n - 1)).collect() };
        let groups = InteractionGroups::new(SURFACE, FEET, InteractionTestMode::And);
        let mut tiles = Vec::new();
        for rows in spans(grid.ys.len()) {
            for cols in spans(grid.xs.len()) {
                let heights = grid.heights(continuum, &cols, &rows);
                let (shape, pose) = grid.shape(&cols, &rows, &heights);
                let collider = world.add_fixed(shape, pose, friction, groups);
                tiles.push(Tile { cols, rows: rows.clone(), collider, heights });
            }
        }
        Surface { grid, tiles }
    }

    /// Number of tiles.
    #[cfg(test)]
    fn tile_count(&self) -> usize {
        self.tiles.len()
    }

    /// Rebuilds the tiles whose heights differ from `continuum`'s now; returns how many.
    pub fn update(&mut self, world: &mut RockWorld, continuum: &Continuum) -> usize {
        let mut rebuilt = 0;
        for tile in &mut self.tiles {
            let heights = self.grid.heights(continuum, &tile.cols, &tile.rows);
            if heights == tile.heights {
                continue;
            }
            let (shape, pose) = self.grid.shape(&tile.cols, &tile.rows, &heights);
            let c = &mut world.colliders[tile.collider];
            c.set_shape(shape);
            c.set_position(pose);
            tile.heights = heights;
            rebuilt += 1;
        }
        rebuilt
    }
}

impl Grid {
    /// The continuum's heights at a tile's vertices, column-major over (local row,
    /// column), local row r at world y `ys[rows.end() - r]`.
    fn heights(&self, continuum: &Continuum, cols: &RangeInclusive<usize>, rows: &RangeInclusive<usize>) -> Vec<f32> {
        let mut out = Vec::with_capacity(cols.clone().count() * rows.clone().count());
        for c in cols.clone() {
            for r in rows.clone().rev() {
                out.push(continuum.height_at(self.xs[c], self.ys[r]) as f32);
            }
        }
        out
    }

    /// A tile's shape and pose from its heights: origin at its centre and mid height.
    fn shape(&self, cols: &RangeInclusive<usize>, rows: &RangeInclusive<usize>, heights: &[f32]) -> (SharedShape, Pose) {
        let (nc, nr) = (cols.clone().count(), rows.clone().count());
        let (lo, hi) = heights.iter().fold((f32::MAX, f32::MIN), |(lo, hi), &h| (lo.min(h), hi.max(h)));
        let mid = 0.5 * (lo + hi);
        let data = heights.iter().map(|h| h - mid).collect();
        let (xa, xb, ya, yb) = (self.xs[*cols.start()], self.xs[*cols.end()], self.ys[*rows.start()], self.ys[*rows.end()]);
        let scale = Vector::new((xb - xa) as f32, 1.0, (yb - ya) as f32);
        let centre = Vector::new((0.5 * (xa + xb)) as f32, (0.5 * (ya + yb)) as f32, mid);
        let pose = Pose::from_parts(centre, Rotation::from_rotation_x(std::f32::consts::FRAC_PI_2));
        (SharedShape::heightfield_with_flags(Array2::new(nr, nc, data), scale, HeightFieldFlags::FIX_INTERNAL_EDGES), pose)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pile::multiscale::continuum::test_wedge as wedge;

    /// Height of the surface under (x, y), cast from above onto every tile [m].
    fn cast(world: &RockWorld, x: f64, y: f64) -> Option<f64> {
        let ray = Ray::new(Vector::new(x as f32, y as f32, 10.0), Vector::new(0.0, 0.0, -1.0));
        let hits = world.colliders.iter().filter_map(|(_, c)| c.shape().cast_ray(c.position(), &ray, 100.0, true));
        hits.fold(None, |m: Option<f32>, t| Some(m.map_or(t, |m| m.min(t)))).map(|t| 10.0 - t as f64)
    }

    #[test]
    fn the_tiles_stand_where_the_grid_says_with_no_gap_between_them() {
        let c = wedge();
        let mut world = RockWorld::new(0.01, 1);
        let s = Surface::build(&mut world, &c, 1, 1.0, 1.0);
        assert!(s.tile_count() > 20, "{} tiles", s.tile_count());
        // On a fine grid of points, tile edges and the grid's edges among them.
        for ix in 0..=70 {
            for iy in 0..=40 {
                let (x, y) = (-1.0 + ix as f64 * 0.1, -2.0 + iy as f64 * 0.1);
                let z = cast(&world, x, y).unwrap_or_else(|| panic!("no surface under ({x}, {y})"));
                let expect = c.height_at(x, y);
                assert!((z - expect).abs() < 0.1, "at ({x}, {y}): {z} vs {expect}");
            }
        }
    }

    /// The lowest z of the contact normals on a foot of radius 0.1 m whose centre is
    /// `dz` above the flat top of the test wedge, after one step; `None` without contact.
    fn foot_contact(dz: f64) -> Option<f32> {
        let c = wedge();
        let mut world = RockWorld::new(0.01, 1);
        Surface::build(&mut world, &c, 1, 1.0, 1.0);
        // Dynamic: rapier finds no contacts between two bodies that are not (one step
        // under gravity moves it half a millimetre).
        let (x, y) = (4.55, 0.35);
        let z = c.height_at(x, y) + dz;
        let body = world.bodies.insert(RigidBodyBuilder::dynamic().translation(Vector::new(x as f32, y as f32, z as f32)));
        let foot = ColliderBuilder::ball(0.1).collision_groups(crate::pile::multiscale::FEET_ON_SURFACE);
        let foot = world.colliders.insert_with_parent(foot, body, &mut world.bodies);
        world.step();
        let mut lowest: Option<f32> = None;
        for pair in world.narrow_phase.contact_pairs_with(foot) {
            for m in pair.manifolds().iter().filter(|m| !m.points.is_empty()) {
                // The manifold's normal points from collider1 to collider2.
                let n = if pair.collider1 == foot { -m.data.normal.z } else { m.data.normal.z };
                lowest = Some(lowest.map_or(n, |l| l.min(n)));
            }
        }
        lowest
    }

    #[test]
    fn the_surface_holds_a_foot_up_and_never_presses_it_down() {
        // Its centre over the surface, the foot 5 cm into it: pushed straight up.
        let above = foot_contact(0.05).expect("a foot 5 cm into the surface touches it");
        assert!(above > 0.9, "normal z on the foot {above}");
        // Its centre under the surface: inside the fines, no contact at all. (A plain
        // height field pushes it down here, normal z -0.45 on the foot, and tilts the
        // normal of the foot resting on it to 0.45 by an internal edge.)
        assert_eq!(foot_contact(-0.05), None);
        assert_eq!(foot_contact(-0.09), None);
    }

    #[test]
    fn only_the_tiles_over_a_change_are_rebuilt() {
        let mut c = wedge();
        let mut world = RockWorld::new(0.01, 1);
        let mut s = Surface::build(&mut world, &c, 1, 1.0, 1.0);
        assert_eq!(s.update(&mut world, &c), 0);
        // A scoop 10 cm wide in x and 2 m across touches one column of tiles.
        c.scoop(3.0, 0.2, 1.0, 1.0, 1.0, 100.0);
        let rebuilt = s.update(&mut world, &c);
        assert!((1..=6).contains(&rebuilt), "{rebuilt} of {} tiles rebuilt", s.tile_count());
        // Next to the dented cell's centre (a vertex): the surface there is the dent's.
        let z = cast(&world, 3.06, 0.06).unwrap();
        assert!((z - c.height_at(3.05, 0.05)).abs() < 0.15, "{z} vs {}", c.height_at(3.05, 0.05));
        assert!(c.height_at(3.05, 0.05) < c.height_at(3.25, 0.05) - 0.5, "the scoop left no dent");
        assert_eq!(s.update(&mut world, &c), 0);
    }
}
