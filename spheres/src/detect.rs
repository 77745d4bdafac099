//! Finding contacts once a step: sphere pairs through a uniform grid, spheres against
//! every shape, each within the solver's margin; the last step's impulses carried over
//! to the same pairs (warm start) by a merge of the two sorted lists.

use nalgebra::Vector3;

use super::contact::{Contact, Other};
use super::params::SolverParams;
use super::world::SphereWorld;

/// Finds this step's contacts and warms them with the last step's impulses.
pub(crate) fn find(world: &mut SphereWorld, params: &SolverParams) {
    let n = world.bodies.len();
    let margin = params.margin_m;
    // Spheres over twice the mean radius (a pile's oversize boulders) are checked
    // against every sphere, so that the grid's cells fit the rest: one boulder would
    // otherwise make every cell hold dozens of small spheres.
    let big_r = 2.0 * world.bodies.iter().map(|b| b.r).sum::<f64>() / n.max(1) as f64;
    let bigs: Vec<usize> = (0..n).filter(|&i| world.bodies[i].r > big_r).collect();
    let d_max = world.bodies.iter().filter(|b| b.r <= big_r).map(|b| 2.0 * b.r).fold(0.0, f64::max);
    // The grid spans the spheres with finite centres (a diverged one sits in cell 0
    // and touches nothing, as its distances are not finite).
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for b in world.bodies.iter().filter(|b| b.x.iter().all(|c| c.is_finite())) {
        lo = lo.inf(&b.x);
        hi = hi.sup(&b.x);
    }
    if lo.x > hi.x {
        (lo, hi) = (Vector3::zeros(), Vector3::zeros());
    }
    // Cells one largest diameter (plus margin) across, coarser if the spheres are
    // spread so far that the grid would hold more than 8 cells a sphere.
    let mut cell = d_max + margin;
    let dims = |cell: f64| (hi - lo).map(|e| (e / cell).floor().clamp(0.0, 1e6) as usize + 1);
    let count = |d: Vector3<usize>| d.x.saturating_mul(d.y).saturating_mul(d.z);
    while count(dims(cell)) > 8 * n + 64 {
        cell *= 2.0;
    }
    let dims = dims(cell);
    let cell_of = |x: &Vector3<f64>| ((x - lo) / cell).map(|c| c.floor() as usize).zip_map(&dims, |c, d| c.min(d - 1));
    let index = |c: Vector3<usize>| (c.z * dims.y + c.y) * dims.x + c.x;

    // Counting sort of the spheres by cell: a cell's spheres are one run of `order`,
    // and the three cells along x of a row are one run too.
    let grid = &mut world.grid;
    let ncell = dims.iter().product::<usize>();
    grid.start.clear();
    grid.start.resize(ncell + 1, 0);
    grid.cells.clear();
    grid.cells.extend(world.bodies.iter().map(|b| index(cell_of(&b.x)) as u32));
    for &c in &grid.cells {
        grid.start[c as usize + 1] += 1;
    }
    for k in 0..ncell {
        grid.start[k + 1] += grid.start[k];
    }
    grid.order.clear();
    grid.order.resize(n, 0);
    grid.fill.clone_from(&grid.start);
    for (i, &c) in grid.cells.iter().enumerate() {
        grid.order[grid.fill[c as usize] as usize] = i as u32;
        grid.fill[c as usize] += 1;
    }

    let old = std::mem::take(&mut world.contacts);
    let mut contacts = Vec::with_capacity(old.len() + 16);
    let mut segment = std::mem::take(&mut world.grid.partners);
    for a in 0..n {
        segment.clear();
        let ba = &world.bodies[a];
        if ba.r > big_r {
            // A big sphere against every later sphere.
            segment.extend((a + 1..n).filter_map(|j| pair(world, a, j, margin)));
        } else {
            let c = cell_of(&ba.x);
            for z in c.z.saturating_sub(1)..=(c.z + 1).min(dims.z - 1) {
                for y in c.y.saturating_sub(1)..=(c.y + 1).min(dims.y - 1) {
                    let row = index(Vector3::new(0, y, z));
                    let (x0, x1) = (c.x.saturating_sub(1), (c.x + 1).min(dims.x - 1));
                    let (from, to) = (world.grid.start[row + x0] as usize, world.grid.start[row + x1 + 1] as usize);
                    let small = world.grid.order[from..to].iter().map(|&j| j as usize).filter(|&j| j > a && world.bodies[j].r <= big_r);
                    segment.extend(small.filter_map(|j| pair(world, a, j, margin)));
                }
            }
            // A small sphere against every later big one.
            segment.extend(bigs.iter().copied().filter(|&j| j > a).filter_map(|j| pair(world, a, j, margin)));
        }
        // A frozen sphere touches no shape; the others each shape they do not pass through.
        let shapes = world.shapes.iter().enumerate().filter(|&(k, _)| !ba.frozen() && (k >= 64 || world.traits[a].ignores & (1 << k) == 0));
        for (k, shape) in shapes {
            let Some((nrm, sep)) = shape.separation(&ba.x, ba.r, margin) else { continue };
            let point = ba.x - nrm * ba.r;
            let k_n = ba.inv_m;
            segment.push(Contact::new(
                (a as u32, Other::Shape(k as u32)),
                nrm,
                (-nrm * ba.r, point),
                sep,
                shape.velocity_at(&point),
                (k_n, k_n + ba.r * ba.r * ba.inv_i, ba.inv_i),
                ba.r,
                shape.friction(),
            ));
        }
        segment.sort_by_key(Contact::key);
        contacts.append(&mut segment);
    }
    world.grid.partners = segment;

    // Warm start: the same pair's impulses from the last step (both lists sorted).
    let mut k = 0;
    for c in contacts.iter_mut() {
        while k < old.len() && old[k].key() < c.key() {
            k += 1;
        }
        if k < old.len() && old[k].key() == c.key() {
            c.lambda_n = old[k].lambda_n;
            // Friction kept in the new tangent plane.
            c.lambda_t = old[k].lambda_t - c.n * c.n.dot(&old[k].lambda_t);
            c.lambda_roll = old[k].lambda_roll;
        }
    }
    world.contacts = contacts;
}

/// The contact of spheres `a` and `j` when they are within `margin` of each other
/// and not both frozen (two frozen spheres have nothing to solve).
fn pair(world: &SphereWorld, a: usize, j: usize, margin: f64) -> Option<Contact> {
    let (ba, bj) = (&world.bodies[a], &world.bodies[j]);
    if ba.frozen() && bj.frozen() {
        return None;
    }
    let d = ba.x - bj.x;
    let reach = ba.r + bj.r + margin;
    let d2 = d.norm_squared();
    if d2 >= reach * reach || d2 <= 1e-24 {
        return None;
    }
    let dist = d2.sqrt();
    let nrm = d / dist;
    let k_n = ba.inv_m + bj.inv_m;
    let k_t = k_n + ba.r * ba.r * ba.inv_i + bj.r * bj.r * bj.inv_i;
    Some(Contact::new(
        (a as u32, Other::Sphere(j as u32)),
        nrm,
        (-nrm * ba.r, nrm * bj.r),
        dist - ba.r - bj.r,
        Vector3::zeros(),
        (k_n, k_t, ba.inv_i + bj.inv_i),
        ba.r * bj.r / (ba.r + bj.r),
        0.5 * (world.traits[a].friction + world.traits[j].friction),
    ))
}
