//! Speed probe for the rock pile's speed target (#19), not a pile model: how fast a
//! purpose-built contact solver steps about 1,000 rigid spheres, side by side with
//! rapier3d stepping the same spheres (balls) from the same pour, in alternating
//! rounds on one core. The multiscale pile's 1,019 hulls on their feet run at
//! 1.1-1.6x real time; this asks how much of that is rapier and how much the shapes.
//!
//! The solver: soft-step sequential impulses (Box2D v3's scheme). Per substep:
//! gravity, warm start, a soft solve with bias (contact stiffness `CONTACT_HZ`,
//! damping ratio `CONTACT_ZETA`), position integration, a relax pass without bias.
//! Coulomb friction in a cone, rolling resistance (the moment at most `MU_ROLL` x
//! radius x normal force; env `MU_ROLL`, default 0.3), impulses carried over between
//! steps by pair. Contacts are found once a step in a uniform grid, within `MARGIN`.
//! rapier has no rolling resistance: its balls get angular damping in its place.
//!
//! Both pour the same spheres into a heap against a back wall between side walls,
//! settle 6 s, rest 5 s, then a kinematic plate pair (a bucket's floor and back) is
//! driven into the face for 4 s. Prints the real-time factor of each phase, the
//! ratio of the walls (median of per-round ratios), and what each heap did: its toe,
//! top and face angle, its creep at rest, and the bucket's reaction.
//! Run: `cargo run --release -p loader-gym-plant --example sphere_probe [n] [dt_ms]
//! [substeps] [rounds]` (defaults 1019, 10, 2, 3), pinned with `taskset -c 1`.

use std::collections::HashMap;
use std::time::Instant;

type V = [f32; 3];

fn add(a: V, b: V) -> V {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn mul(a: V, s: f32) -> V {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn dot(a: V, b: V) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V, b: V) -> V {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn len(a: V) -> f32 {
    dot(a, a).sqrt()
}

/// Gravity [m/s^2].
const G: V = [0.0, 0.0, -9.81];
/// Rock density [kg/m^3].
const DENSITY: f32 = 2700.0;
/// Rock-on-rock and rock-on-steel friction [-].
const MU: f32 = 0.7;
/// Rolling resistance `MU_ROLL`: the moment is at most this x radius x normal force [-].
fn mu_roll() -> f32 {
    std::env::var("MU_ROLL").ok().and_then(|s| s.parse().ok()).unwrap_or(0.3)
}
/// Contacts kept this far apart [m] (speculative).
const MARGIN: f32 = 0.02;
/// Soft contact: stiffness [Hz] and damping ratio [-].
const CONTACT_HZ: f32 = 30.0;
const CONTACT_ZETA: f32 = 10.0;
/// The most a contact pushes apart in one substep [m/s].
const MAX_PUSH: f32 = 3.0;

/// Index of the static world (planes), never a sphere.
const WORLD: u32 = u32::MAX;

struct Contact {
    i: u32,
    j: u32,
    /// Normal from i to j.
    n: V,
    /// Offsets from the centres to the contact point.
    ri: V,
    rj: V,
    /// Separation at the step's start [m], and the plane's velocity for world contacts.
    v_world: V,
    mass_n: f32,
    mass_t: f32,
    inv_rot: f32,
    roll_arm: f32,
    lambda: [f32; 4], // normal, friction (2 tangents' vector stored as x, y, z in 1..4)
    roll: V,
}

struct Plane {
    p: V,
    n: V,
    /// Extent: (centre, u axis, half u, v axis, half v); None = infinite.
    patch: Option<(V, f32, V, f32)>,
    v: V,
}

/// One sphere: position [m], radius [m], velocity [m/s], 1 / mass [1/kg], angular
/// velocity [rad/s], 1 / moment of inertia [1/(kg m^2)]; one cache line.
#[derive(Clone, Copy)]
#[repr(C, align(64))]
struct Body {
    x: V,
    r: f32,
    v: V,
    inv_m: f32,
    w: V,
    inv_i: f32,
}

struct World {
    b: Vec<Body>,
    planes: Vec<Plane>,
    contacts: Vec<Contact>,
    warm: HashMap<u64, ([f32; 4], V)>,
    cell: f32,
    lo: V,
    dims: [usize; 3],
    ncell: usize,
    mu_roll: f32,
    /// Impulse the last step's contacts put on plane k [N s].
    plane_impulse: Vec<V>,
}

impl World {
    fn add_sphere(&mut self, x: V, r: f32) {
        let m = DENSITY * 4.0 / 3.0 * std::f32::consts::PI * r * r * r;
        self.b.push(Body { x, r, v: [0.0; 3], inv_m: 1.0 / m, w: [0.0; 3], inv_i: 1.0 / (0.4 * m * r * r) });
    }

    fn cell_of(&self, x: V) -> [usize; 3] {
        let mut c = [0; 3];
        for k in 0..3 {
            c[k] = (((x[k] - self.lo[k]) / self.cell).floor().max(0.0) as usize).min(self.dims[k] - 1);
        }
        c
    }

    /// Finds every pair and plane within `MARGIN`, carrying over last step's impulses.
    fn find_contacts(&mut self) {
        let n = self.b.len();
        // Bodies sorted by cell (counting sort): each cell's bodies are one run.
        let cells: Vec<u32> = (0..n)
            .map(|i| {
                let c = self.cell_of(self.b[i].x);
                ((c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]) as u32
            })
            .collect();
        let ncell = self.ncell;
        let mut start = vec![0u32; ncell + 1];
        for &c in &cells {
            start[c as usize + 1] += 1;
        }
        for k in 0..ncell {
            start[k + 1] += start[k];
        }
        let mut fill = start.clone();
        let mut order = vec![0u32; n];
        for (i, &c) in cells.iter().enumerate() {
            order[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
        let old = std::mem::take(&mut self.contacts);
        let mut warm = std::mem::take(&mut self.warm);
        for c in &old {
            warm.insert(((c.i as u64) << 32) | c.j as u64, (c.lambda, c.roll));
        }
        let mut contacts = Vec::with_capacity(old.len() + 64);
        let (dx_, dy_) = (1usize, self.dims[0]);
        let dz_ = self.dims[0] * self.dims[1];
        for i in 0..n {
            let c = self.cell_of(self.b[i].x);
            let (xi, ri) = (self.b[i].x, self.b[i].r);
            for dz in -1i64..=1 {
                let cz = c[2] as i64 + dz;
                if cz < 0 || cz >= self.dims[2] as i64 {
                    continue;
                }
                for dy in -1i64..=1 {
                    let cy = c[1] as i64 + dy;
                    if cy < 0 || cy >= self.dims[1] as i64 {
                        continue;
                    }
                    // The three cells along x are one contiguous run of the sorted bodies.
                    let row = cz as usize * dz_ + cy as usize * dy_;
                    let x0 = (c[0] as i64 - 1).max(0) as usize;
                    let x1 = (c[0] + 1).min(self.dims[0] - 1);
                    let (lo, hi) = (start[row + x0 * dx_] as usize, start[row + x1 * dx_ + 1] as usize);
                    for &j in &order[lo..hi] {
                        let ju = j as usize;
                        if ju <= i {
                            continue;
                        }
                        let d = sub(self.b[ju].x, xi);
                        let d2 = dot(d, d);
                        let reach = ri + self.b[ju].r + MARGIN;
                        if d2 < reach * reach && d2 > 1e-12 {
                            let dist = d2.sqrt();
                            contacts.push(self.contact(i as u32, j, mul(d, 1.0 / dist), [0.0; 3], &warm));
                        }
                    }
                }
            }
            for (k, p) in self.planes.iter().enumerate() {
                let sep = dot(sub(self.b[i].x, p.p), p.n) - self.b[i].r;
                if sep >= MARGIN {
                    continue;
                }
                if let Some((u, hu, v, hv)) = p.patch {
                    let d = sub(self.b[i].x, p.p);
                    if dot(d, u).abs() > hu || dot(d, v).abs() > hv || sep < -self.b[i].r {
                        continue;
                    }
                }
                let c = self.contact(WORLD - 1 - k as u32, i as u32, p.n, p.v, &warm);
                contacts.push(c);
            }
        }
        warm.clear();
        self.warm = warm;
        self.contacts = contacts;
    }

    fn contact(&self, i: u32, j: u32, n: V, v_world: V, warm: &HashMap<u64, ([f32; 4], V)>) -> Contact {
        let ju = j as usize;
        let (inv_mi, inv_ii, ri_len) =
            if i >= WORLD - 64 { (0.0, 0.0, 0.0) } else { (self.b[i as usize].inv_m, self.b[i as usize].inv_i, self.b[i as usize].r) };
        let rj_len = self.b[ju].r;
        let k_n = inv_mi + self.b[ju].inv_m;
        let k_t = k_n + ri_len * ri_len * inv_ii + rj_len * rj_len * self.b[ju].inv_i;
        let (lambda, roll) = warm.get(&(((i as u64) << 32) | j as u64)).copied().unwrap_or(([0.0; 4], [0.0; 3]));
        Contact {
            i,
            j,
            n,
            ri: mul(n, ri_len),
            rj: mul(n, -rj_len),
            v_world,
            mass_n: 1.0 / k_n,
            mass_t: 1.0 / k_t,
            inv_rot: 1.0 / (inv_ii + self.b[ju].inv_i),
            roll_arm: if i >= WORLD - 64 { rj_len } else { ri_len * rj_len / (ri_len + rj_len) },
            lambda,
            roll,
        }
    }

    fn solve(&mut self, h: f32, use_bias: bool) {
        let omega = 2.0 * std::f32::consts::PI * CONTACT_HZ;
        let a = h * omega * (2.0 * CONTACT_ZETA + h * omega);
        let (bias_rate, mass_scale, impulse_scale) = (omega / (2.0 * CONTACT_ZETA + h * omega), a / (1.0 + a), 1.0 / (1.0 + a));
        let mut contacts = std::mem::take(&mut self.contacts);
        let mu_roll = self.mu_roll;
        for c in contacts.iter_mut() {
            let j = c.j as usize;
            let world = c.i >= WORLD - 64;
            let i = if world { j } else { c.i as usize };
            // Both sides' state in locals; written back once.
            let (mut vi, mut wi, inv_mi, inv_ii) =
                if world { (c.v_world, [0.0; 3], 0.0, 0.0) } else { (self.b[i].v, self.b[i].w, self.b[i].inv_m, self.b[i].inv_i) };
            let (mut vj, mut wj, inv_mj, inv_ij) = (self.b[j].v, self.b[j].w, self.b[j].inv_m, self.b[j].inv_i);
            let sep = if world { self.plane_sep(c) } else { len(sub(self.b[j].x, self.b[i].x)) - self.b[j].r - self.b[i].r };
            let apply = |p: V, ang: V, vi: &mut V, wi: &mut V, vj: &mut V, wj: &mut V| {
                *vj = add(*vj, mul(p, inv_mj));
                *wj = add(*wj, mul(add(cross(c.rj, p), ang), inv_ij));
                *vi = sub(*vi, mul(p, inv_mi));
                *wi = sub(*wi, mul(add(cross(c.ri, p), ang), inv_ii));
            };
            let rel = |vi: V, wi: V, vj: V, wj: V| sub(add(vj, cross(wj, c.rj)), add(vi, cross(wi, c.ri)));
            let vn = dot(rel(vi, wi, vj, wj), c.n);
            let (bias, ms, is) = if sep > 0.0 {
                (sep / h, 1.0, 0.0)
            } else if use_bias {
                ((bias_rate * sep).max(-MAX_PUSH), mass_scale, impulse_scale)
            } else {
                (0.0, 1.0, 0.0)
            };
            let d = -c.mass_n * ms * (vn + bias) - is * c.lambda[0];
            let new = (c.lambda[0] + d).max(0.0);
            let d = new - c.lambda[0];
            c.lambda[0] = new;
            apply(mul(c.n, d), [0.0; 3], &mut vi, &mut wi, &mut vj, &mut wj);
            // Friction in the tangent plane, within the cone.
            let vr = rel(vi, wi, vj, wj);
            let vt = sub(vr, mul(c.n, dot(vr, c.n)));
            let old = [c.lambda[1], c.lambda[2], c.lambda[3]];
            let mut f = sub(old, mul(vt, c.mass_t));
            let max_f = MU * c.lambda[0];
            let fl = len(f);
            if fl > max_f {
                f = mul(f, max_f / fl);
            }
            c.lambda[1..4].copy_from_slice(&f);
            apply(sub(f, old), [0.0; 3], &mut vi, &mut wi, &mut vj, &mut wj);
            // Rolling resistance.
            let wr = sub(wj, wi);
            let old = c.roll;
            let mut m = sub(old, mul(wr, c.inv_rot));
            let max_m = mu_roll * c.roll_arm * c.lambda[0];
            let ml = len(m);
            if ml > max_m {
                m = mul(m, max_m / ml);
            }
            c.roll = m;
            apply([0.0; 3], sub(m, old), &mut vi, &mut wi, &mut vj, &mut wj);
            self.b[j].v = vj;
            self.b[j].w = wj;
            if !world {
                self.b[i].v = vi;
                self.b[i].w = wi;
            }
        }
        self.contacts = contacts;
    }

    /// A world contact's current separation from its plane.
    fn plane_sep(&self, c: &Contact) -> f32 {
        let k = (WORLD - 1 - c.i) as usize;
        let p = &self.planes[k];
        dot(sub(self.b[c.j as usize].x, p.p), p.n) - self.b[c.j as usize].r
    }

    /// Applies impulse `p` at the contact point and angular impulse `ang` (to j; the
    /// opposite to i).
    fn apply(&mut self, c: &Contact, p: V, ang: V) {
        let j = c.j as usize;
        self.b[j].v = add(self.b[j].v, mul(p, self.b[j].inv_m));
        self.b[j].w = add(self.b[j].w, mul(add(cross(c.rj, p), ang), self.b[j].inv_i));
        if c.i < WORLD - 64 {
            let i = c.i as usize;
            self.b[i].v = sub(self.b[i].v, mul(p, self.b[i].inv_m));
            self.b[i].w = sub(self.b[i].w, mul(add(cross(c.ri, p), ang), self.b[i].inv_i));
        }
    }

    fn warm_start(&mut self) {
        let contacts = std::mem::take(&mut self.contacts);
        for c in &contacts {
            let p = add(mul(c.n, c.lambda[0]), [c.lambda[1], c.lambda[2], c.lambda[3]]);
            self.apply(c, p, c.roll);
        }
        self.contacts = contacts;
    }

    fn step(&mut self, dt: f32, substeps: usize) {
        self.find_contacts();
        let h = dt / substeps as f32;
        for _ in 0..substeps {
            for b in self.b.iter_mut() {
                b.v = add(b.v, mul(G, h));
            }
            self.warm_start();
            self.solve(h, true);
            for i in 0..self.b.len() {
                self.b[i].x = add(self.b[i].x, mul(self.b[i].v, h));
            }
            for p in self.planes.iter_mut() {
                p.p = add(p.p, mul(p.v, h));
            }
            self.solve(h, false);
        }
        self.plane_impulse = vec![[0.0; 3]; self.planes.len()];
        for c in &self.contacts {
            if c.i >= WORLD - 64 {
                let k = (WORLD - 1 - c.i) as usize;
                let p = add(mul(c.n, c.lambda[0]), [c.lambda[1], c.lambda[2], c.lambda[3]]);
                self.plane_impulse[k] = sub(self.plane_impulse[k], mul(p, substeps as f32));
            }
        }
    }

    fn max_speed(&self) -> f32 {
        self.b.iter().map(|b| len(b.v)).fold(0.0, f32::max)
    }
}

/// A small xorshift generator (the probe's own; determinism within the run).
struct Rng(u64);
impl Rng {
    fn f(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// The pour: sphere centres and radii on a lattice over the heap's region, sizes
/// normal around `mean_d` (sd 0.2 of it, within 0.6-1.5 of it).
fn pour(n: usize, mean_d: f32, back: f32, width: f32) -> Vec<(V, f32)> {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let sizes: Vec<f32> = (0..n)
        .map(|_| {
            let g = (0..6).map(|_| rng.f()).sum::<f32>() - 3.0; // about normal, sd 0.71
            (mean_d * (1.0 + 0.28 * g)).clamp(0.6 * mean_d, 1.5 * mean_d)
        })
        .collect();
    let d_max = sizes.iter().cloned().fold(0.0, f32::max);
    let per_row = ((width - 0.1) / (d_max * 1.05)) as usize;
    let per_col = ((back - 0.3) / (d_max * 1.05)) as usize;
    sizes
        .iter()
        .enumerate()
        .map(|(k, &s)| {
            let (a, b, c) = (k % per_row, (k / per_row) % per_col, k / (per_row * per_col));
            let x = back - 0.5 * d_max - b as f32 * d_max * 1.05 - 0.02 * rng.f();
            let y = -0.5 * width + 0.55 * d_max + a as f32 * d_max * 1.05 + 0.02 * rng.f();
            let z = 0.5 * d_max + c as f32 * d_max * 1.05;
            ([x, y, z], 0.5 * s)
        })
        .collect()
}

/// The heap's toe (the front of all but the 1 % most forward spheres, strays), its
/// top, and its face angle [deg]: the least-squares slope of the surface (the highest
/// sphere top in 0.2 m bins along x, |y| < 0.8 m) where it stands between 20 % and
/// 80 % of the top.
fn heap_shape(spheres: &[(V, f32)]) -> (f32, f32, f32) {
    let mut fronts: Vec<f32> = spheres.iter().map(|(x, r)| x[0] - r).collect();
    fronts.sort_by(f32::total_cmp);
    let toe = fronts[fronts.len() / 100];
    let top = spheres.iter().map(|(x, r)| x[2] + r).fold(0.0, f32::max);
    let mut bins = std::collections::BTreeMap::<i32, f32>::new();
    for (x, r) in spheres.iter().filter(|(x, _)| x[1].abs() < 0.8) {
        let h = bins.entry((x[0] / 0.2).floor() as i32).or_insert(0.0);
        *h = h.max(x[2] + r);
    }
    let pts: Vec<(f32, f32)> =
        bins.iter().map(|(&k, &h)| ((k as f32 + 0.5) * 0.2, h)).filter(|&(_, h)| h > 0.2 * top && h < 0.8 * top).collect();
    let m = pts.len() as f32;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), &(x, y)| (a + x, b + y));
    let (mx, my) = (sx / m, sy / m);
    let (sxy, sxx) = pts.iter().fold((0.0, 0.0), |(a, b), &(x, y)| (a + (x - mx) * (y - my), b + (x - mx) * (x - mx)));
    (toe, top, (sxy / sxx).atan().to_degrees())
}

/// Heap region: the back wall at `BACK` [m], side walls `WIDTH` apart [m].
const BACK: f32 = 4.0;
const WIDTH: f32 = 2.8;
/// The bucket: floor 1.2 m deep, 5 cm over the ground, back plate 1 m tall, driven
/// at 0.5 m/s from 0.3 m before the toe for 4 s.
const PUSH_SPEED: f32 = 0.5;
const PUSH_S: f32 = 4.0;

/// One engine's run: wall seconds of the pour and settle (6 s), rest (5 s) and push
/// (4 s), and what it ended with.
struct Run {
    walls: [f64; 3],
    report: String,
}

fn custom_run(init: &[(V, f32)], dt: f32, substeps: usize) -> Run {
    let d_max = init.iter().map(|(_, r)| 2.0 * r).fold(0.0, f32::max);
    let mut world = World {
        b: vec![],
        planes: vec![
            Plane { p: [0.0, 0.0, 0.0], n: [0.0, 0.0, 1.0], patch: None, v: [0.0; 3] },
            Plane { p: [BACK, 0.0, 0.0], n: [-1.0, 0.0, 0.0], patch: None, v: [0.0; 3] },
            Plane { p: [0.0, -0.5 * WIDTH, 0.0], n: [0.0, 1.0, 0.0], patch: None, v: [0.0; 3] },
            Plane { p: [0.0, 0.5 * WIDTH, 0.0], n: [0.0, -1.0, 0.0], patch: None, v: [0.0; 3] },
        ],
        contacts: vec![],
        warm: HashMap::new(),
        cell: d_max + MARGIN,
        lo: [-4.0, -0.5 * WIDTH - 0.5, -0.5],
        dims: [0; 3],
        ncell: 0,
        mu_roll: mu_roll(),
        plane_impulse: vec![],
    };
    let extent = [BACK + 4.5, WIDTH + 1.0, 8.0];
    world.dims = [0, 1, 2].map(|k| (extent[k] / world.cell).ceil() as usize);
    world.ncell = world.dims.iter().product();
    for &(x, r) in init {
        world.add_sphere(x, r);
    }
    let run = |world: &mut World, secs: f32| -> f64 {
        let t0 = Instant::now();
        for _ in 0..(secs / dt).round() as usize {
            world.step(dt, substeps);
        }
        t0.elapsed().as_secs_f64()
    };
    let settle = run(&mut world, 6.0);
    let shape = heap_shape(&world.b.iter().map(|b| (b.x, b.r)).collect::<Vec<_>>());
    let speed_settled = world.max_speed();
    let before: Vec<V> = world.b.iter().map(|b| b.x).collect();
    let rest = run(&mut world, 5.0);
    let creep = world.b.iter().zip(&before).map(|(a, b)| len(sub(a.x, *b))).fold(0.0, f32::max);
    let lip_x = shape.0 - 0.3;
    world.planes.push(Plane {
        p: [lip_x - 0.6, 0.0, 0.05],
        n: [0.0, 0.0, 1.0],
        patch: Some(([1.0, 0.0, 0.0], 0.6, [0.0, 1.0, 0.0], 0.5 * WIDTH - 0.1)),
        v: [PUSH_SPEED, 0.0, 0.0],
    });
    world.planes.push(Plane {
        p: [lip_x - 1.2, 0.0, 0.55],
        n: [1.0, 0.0, 0.0],
        patch: Some(([0.0, 0.0, 1.0], 0.5, [0.0, 1.0, 0.0], 0.5 * WIDTH - 0.1)),
        v: [PUSH_SPEED, 0.0, 0.0],
    });
    let t0 = Instant::now();
    let mut fx = vec![];
    for _ in 0..(PUSH_S / dt).round() as usize {
        world.step(dt, substeps);
        let k = world.planes.len();
        fx.push((world.plane_impulse[k - 1][0] + world.plane_impulse[k - 2][0]) / dt);
    }
    let push = t0.elapsed().as_secs_f64();
    let moving = world.b.iter().filter(|b| len(b.v) > 0.01).count();
    let f_end = -fx[fx.len() - 50..].iter().sum::<f32>() / 50.0;
    Run {
        walls: [settle, rest, push],
        report: format!(
            "settled: toe {:.2} m, top {:.2} m, face {:.0} deg, max speed {speed_settled:.4} m/s; at rest 5 s: largest move {creep:.4} m; pushed: {moving} moving over 1 cm/s, bucket resistance (last 0.5 s, normal and friction) {:.1} kN; {} contacts",
            shape.0,
            shape.1,
            shape.2,
            f_end / 1e3,
            world.contacts.len()
        ),
    }
}

/// rapier's balls' angular damping [1/s], in place of rolling resistance.
const RAPIER_ANGULAR_DAMPING: f32 = 100.0;

fn rapier_run(init: &[(V, f32)], dt: f32, substeps: usize) -> Run {
    use rapier3d::prelude::*;
    let mut bodies = RigidBodySet::new();
    let mut colliders = ColliderSet::new();
    let integration = IntegrationParameters { dt, num_solver_iterations: substeps, ..IntegrationParameters::default() };
    let (mut islands, mut broad, mut narrow) = (IslandManager::new(), BroadPhaseBvh::default(), NarrowPhase::new());
    let (mut joints, mut multibody, mut soft, mut ccd) =
        (ImpulseJointSet::new(), MultibodyJointSet::new(), SoftBodySet::new(), CCDSolver::new());
    let mut pipeline = PhysicsPipeline::new();
    let fixed = |centre: Vector, half: Vector, colliders: &mut ColliderSet, bodies: &mut RigidBodySet| {
        let b = bodies.insert(RigidBodyBuilder::fixed().pose(Pose::from_translation(centre)));
        colliders.insert_with_parent(ColliderBuilder::cuboid(half.x, half.y, half.z).friction(MU).restitution(0.0), b, bodies);
    };
    fixed(Vector::new(0.0, 0.0, -0.5), Vector::new(20.0, WIDTH, 0.5), &mut colliders, &mut bodies);
    fixed(Vector::new(BACK + 0.5, 0.0, 5.0), Vector::new(0.5, WIDTH, 5.0), &mut colliders, &mut bodies);
    for side in [-1.0f32, 1.0] {
        fixed(Vector::new(0.0, side * (0.5 * WIDTH + 0.5), 5.0), Vector::new(20.0, 0.5, 5.0), &mut colliders, &mut bodies);
    }
    let mut handles = vec![];
    for &(x, r) in init {
        // rapier has no rolling resistance; angular damping stands in for it, so that
        // its balls hold a heap too.
        let b = bodies.insert(
            RigidBodyBuilder::dynamic()
                .pose(Pose::from_translation(Vector::new(x[0], x[1], x[2])))
                .angular_damping(RAPIER_ANGULAR_DAMPING)
                .can_sleep(false),
        );
        colliders.insert_with_parent(ColliderBuilder::ball(r).density(DENSITY).friction(MU).restitution(0.0), b, &mut bodies);
        handles.push(b);
    }
    let gravity = Vector::new(0.0, 0.0, -9.81);
    let mut step = |bodies: &mut RigidBodySet, colliders: &mut ColliderSet, narrow: &mut NarrowPhase| {
        pipeline.step(
            gravity,
            &integration,
            &mut islands,
            &mut broad,
            narrow,
            bodies,
            colliders,
            &mut joints,
            &mut multibody,
            &mut soft,
            &mut ccd,
            &(),
            &(),
        );
    };
    let mut run = |secs: f32, bodies: &mut RigidBodySet, colliders: &mut ColliderSet, narrow: &mut NarrowPhase| {
        let t0 = Instant::now();
        for _ in 0..(secs / dt).round() as usize {
            step(bodies, colliders, narrow);
        }
        t0.elapsed().as_secs_f64()
    };
    let spheres = |bodies: &RigidBodySet| -> Vec<(V, f32)> {
        handles.iter().zip(init).map(|(h, (_, r))| (bodies[*h].translation().to_array(), *r)).collect()
    };
    let max_speed = |bodies: &RigidBodySet| handles.iter().map(|h| bodies[*h].linvel().length()).fold(0.0, f32::max);
    let settle = run(6.0, &mut bodies, &mut colliders, &mut narrow);
    let heap = spheres(&bodies);
    let shape = heap_shape(&heap);
    let speed_settled = max_speed(&bodies);
    let rest = run(5.0, &mut bodies, &mut colliders, &mut narrow);
    let creep = spheres(&bodies).iter().zip(&heap).map(|(a, b)| len(sub(a.0, b.0))).fold(0.0, f32::max);
    let lip_x = shape.0 - 0.3;
    let bucket = bodies.insert(
        RigidBodyBuilder::kinematic_velocity_based()
            .pose(Pose::from_translation(Vector::new(lip_x, 0.0, 0.0)))
            .linvel(Vector::new(PUSH_SPEED, 0.0, 0.0)),
    );
    let half_w = 0.5 * WIDTH - 0.1;
    let floor = colliders.insert_with_parent(
        ColliderBuilder::cuboid(0.6, half_w, 0.02).translation(Vector::new(-0.6, 0.0, 0.03)).friction(MU).restitution(0.0),
        bucket,
        &mut bodies,
    );
    let back = colliders.insert_with_parent(
        ColliderBuilder::cuboid(0.02, half_w, 0.5).translation(Vector::new(-1.22, 0.0, 0.55)).friction(MU).restitution(0.0),
        bucket,
        &mut bodies,
    );
    let t0 = Instant::now();
    let mut fx = vec![];
    for _ in 0..(PUSH_S / dt).round() as usize {
        step(&mut bodies, &mut colliders, &mut narrow);
        let mut f = 0.0;
        for plate in [floor, back] {
            for pair in narrow.contact_pairs_with(plate) {
                let sign = if pair.collider1 == plate { 1.0 } else { -1.0 };
                f += sign * pair.total_impulse().x / dt;
            }
        }
        fx.push(f);
    }
    let push = t0.elapsed().as_secs_f64();
    let moving = handles.iter().filter(|h| bodies[**h].linvel().length() > 0.01).count();
    let f_end = fx[fx.len() - 50..].iter().sum::<f32>() / 50.0;
    Run {
        walls: [settle, rest, push],
        report: format!(
            "settled: toe {:.2} m, top {:.2} m, face {:.0} deg, max speed {speed_settled:.4} m/s; at rest 5 s: largest move {creep:.4} m; pushed: {moving} moving over 1 cm/s, bucket resistance (last 0.5 s, normal impulses only) {:.1} kN; {} contact pairs",
            shape.0,
            shape.1,
            shape.2,
            f_end.abs() / 1e3,
            narrow.contact_pairs().filter(|p| p.has_any_active_contact()).count()
        ),
    }
}

fn main() {
    let arg = |k: usize, d: f32| std::env::args().nth(k).map(|s| s.parse().unwrap()).unwrap_or(d);
    let n = arg(1, 1019.0) as usize;
    let dt = arg(2, 10.0) * 1e-3;
    let substeps = arg(3, 2.0) as usize;
    let rounds = arg(4, 3.0) as usize;
    let mean_d = 0.26f32;
    let init = pour(n, mean_d, BACK, WIDTH);
    let mass: f32 = init.iter().map(|(_, r)| DENSITY * 4.0 / 3.0 * std::f32::consts::PI * r * r * r).sum();
    println!(
        "{n} spheres, mean diameter {mean_d} m, {mass:.0} kg, poured between walls {WIDTH} m apart against a back wall; physics step {:.0} ms, {substeps} substeps (rapier: solver iterations); one core; {rounds} alternating rounds",
        dt * 1e3
    );
    let (mut custom, mut rapier) = (vec![], vec![]);
    for _ in 0..rounds {
        custom.push(custom_run(&init, dt, substeps));
        rapier.push(rapier_run(&init, dt, substeps));
    }
    println!("| engine | pour and settle, 6 s: real-time factor | at rest, 5 s | bucket pushed in, 4 s |");
    println!("|---|---|---|---|");
    let sims = [6.0, 5.0, PUSH_S as f64];
    for (name, runs) in [("this probe's solver", &custom), ("rapier3d 0.36.1 (balls)", &rapier)] {
        let cells: Vec<String> = (0..3)
            .map(|k| {
                let mut f: Vec<f64> = runs.iter().map(|r| sims[k] / r.walls[k]).collect();
                f.sort_by(f64::total_cmp);
                format!("{:.1}x ({:.1}-{:.1})", f[f.len() / 2], f[0], f[f.len() - 1])
            })
            .collect();
        println!("| {name} | {} |", cells.join(" | "));
    }
    let ratio = |k: usize| {
        let mut r: Vec<f64> = custom.iter().zip(&rapier).map(|(c, r)| r.walls[k] / c.walls[k]).collect();
        r.sort_by(f64::total_cmp);
        format!("{:.1}x ({:.1}-{:.1})", r[r.len() / 2], r[0], r[r.len() - 1])
    };
    println!("| rapier's wall / this solver's, median of per-round ratios | {} | {} | {} |", ratio(0), ratio(1), ratio(2));
    println!();
    println!("this probe's solver: {}", custom[0].report);
    println!("rapier3d: {}", rapier[0].report);
}
