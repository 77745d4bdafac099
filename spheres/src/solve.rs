//! The step: soft-step sequential impulses (Box2D v3's solver, 3-D, for spheres).
//! Contacts are found once at the start; then per substep of `h = dt / substeps`:
//! gravity, the contacts' impulses applied again (warm start), a solve with a soft
//! bias that pushes overlaps apart at the contact's stiffness, positions advanced,
//! and a relax pass that removes the bias's velocity. Each contact in turn: the
//! normal impulse (never pulling), Coulomb friction within `friction` x normal
//! impulse, and rolling resistance within `rolling_resistance` x rolling arm x
//! normal impulse.

use nalgebra::{Matrix3, Vector3};

use super::contact::{Contact, Other};
use super::detect;
use super::params::SolverParams;
use super::shapes::Shape;
use super::world::{Reaction, SphereWorld};

/// The soft contact's coefficients for a substep of `h` [s]: bias rate [1/s], and the
/// scales of the effective mass and of the accumulated impulse [-] (Box2D v3's soft
/// constraint: a spring of `contact_hz` with damping ratio `contact_damping_ratio`,
/// integrated implicitly).
fn softness(params: &SolverParams, h: f64) -> (f64, f64, f64) {
    let omega = 2.0 * std::f64::consts::PI * params.contact_hz;
    let zeta = params.contact_damping_ratio;
    let a = h * omega * (2.0 * zeta + h * omega);
    (omega / (2.0 * zeta + h * omega), a / (1.0 + a), 1.0 / (1.0 + a))
}

impl SphereWorld {
    /// Advances one step of `params.dt_s`.
    pub fn step(&mut self, params: &SolverParams) {
        step(self, params);
    }
}

fn step(world: &mut SphereWorld, params: &SolverParams) {
    for b in world.bodies.iter_mut() {
        b.x0 = b.x;
    }
    for imp in world.shape_impulse.iter_mut() {
        *imp = (Vector3::zeros(), Vector3::zeros());
    }
    let references: Vec<Vector3<f64>> = world.shapes.iter().map(Shape::reference).collect();
    detect::find(world, params);
    let h = params.dt_s / params.substeps as f64;
    let soft = softness(params, h);
    let gravity = Vector3::new(0.0, 0.0, params.gravity_mps2 * h);
    let mut contacts = std::mem::take(&mut world.contacts);
    // Damping as rapier's, implicit: v <- v / (1 + h c) per substep.
    let damp = 1.0 / (1.0 + h * params.damping_per_s);
    for s in 0..params.substeps {
        for b in world.bodies.iter_mut().filter(|b| !b.frozen()) {
            b.v += gravity;
            if params.damping_per_s > 0.0 {
                b.v *= damp;
                b.w *= damp;
            }
        }
        for c in &contacts {
            let mut s = Sides::load(world, c);
            s.push(c, c.n * c.lambda_n + c.lambda_t, c.lambda_roll);
            s.store(world, c, &references);
        }
        // Time into the step at the end of this substep's position update [s].
        let t = (s + 1) as f64 * h;
        solve(world, &references, &mut contacts, params, h, t - h, Some(soft));
        for b in world.bodies.iter_mut() {
            b.x += b.v * h;
        }
        for shape in world.shapes.iter_mut() {
            advance(shape, h);
        }
        solve(world, &references, &mut contacts, params, h, t, None);
    }
    world.contacts = contacts;
    world.reactions = world.shape_impulse.iter().map(|(p, l)| Reaction { force: p / params.dt_s, moment: l / params.dt_s }).collect();
}

/// Carries a box along its velocities for `h`; the rotation by the Cayley transform,
/// which stays orthonormal and uses only exactly rounded operations.
fn advance(shape: &mut Shape, h: f64) {
    if let Shape::Box { centre, rotation, velocity, angular_velocity, .. } = shape {
        *centre += *velocity * h;
        if *angular_velocity != Vector3::zeros() {
            let k = angular_velocity.cross_matrix() * (0.5 * h);
            let id = Matrix3::identity();
            if let Some(inv) = (id - k).try_inverse() {
                *rotation = inv * (id + k) * *rotation;
            }
        }
    }
}

/// Both sides of a contact while it is worked on: copies of their velocities (a
/// shape's material velocity and no spin), their inverse masses and inertias (a
/// shape's 0), and what was pushed on them, written back once by `store`.
struct Sides {
    va: Vector3<f64>,
    wa: Vector3<f64>,
    vb: Vector3<f64>,
    wb: Vector3<f64>,
    inv: [f64; 4],
    pushed: (Vector3<f64>, Vector3<f64>),
}

impl Sides {
    fn load(world: &SphereWorld, c: &Contact) -> Self {
        let a = &world.bodies[c.a as usize];
        let (vb, wb, inv_mb, inv_ib) = match c.b {
            Other::Sphere(j) => {
                let b = &world.bodies[j as usize];
                (b.v, b.w, b.inv_m, b.inv_i)
            }
            Other::Shape(_) => (c.ub, Vector3::zeros(), 0.0, 0.0),
        };
        Sides { va: a.v, wa: a.w, vb, wb, inv: [a.inv_m, a.inv_i, inv_mb, inv_ib], pushed: (Vector3::zeros(), Vector3::zeros()) }
    }

    /// Velocity of `a`'s contact point relative to the other side's [m/s].
    fn relative(&self, c: &Contact) -> Vector3<f64> {
        self.va + self.wa.cross(&c.ra) - (self.vb + self.wb.cross(&c.rb))
    }

    /// Impulse `p` at the contact point and angular impulse `l` on `a`, their
    /// opposites on the other side.
    fn push(&mut self, c: &Contact, p: Vector3<f64>, l: Vector3<f64>) {
        let [inv_ma, inv_ia, inv_mb, inv_ib] = self.inv;
        self.va += p * inv_ma;
        self.wa += (c.ra.cross(&p) + l) * inv_ia;
        self.vb -= p * inv_mb;
        self.wb -= (c.rb.cross(&p) + l) * inv_ib;
        self.pushed.0 += p;
        self.pushed.1 += l;
    }

    /// Writes the velocities back; a shape's share goes to its reaction.
    fn store(self, world: &mut SphereWorld, c: &Contact, references: &[Vector3<f64>]) {
        let a = &mut world.bodies[c.a as usize];
        (a.v, a.w) = (self.va, self.wa);
        match c.b {
            Other::Sphere(j) => {
                let b = &mut world.bodies[j as usize];
                (b.v, b.w) = (self.vb, self.wb);
            }
            Other::Shape(k) => {
                let (p, l) = self.pushed;
                let (lin, ang) = &mut world.shape_impulse[k as usize];
                *lin -= p;
                *ang -= (c.rb - references[k as usize]).cross(&p) + l;
            }
        }
    }
}

/// One pass over the contacts; with `soft`, the biased solve, else the relax pass.
/// `t` is the time into the step [s] (a shape's contact tracks its separation by
/// the motion since the step's start).
fn solve(
    world: &mut SphereWorld,
    references: &[Vector3<f64>],
    contacts: &mut [Contact],
    params: &SolverParams,
    h: f64,
    t: f64,
    soft: Option<(f64, f64, f64)>,
) {
    for c in contacts.iter_mut() {
        let a = &world.bodies[c.a as usize];
        let sep = match c.b {
            Other::Sphere(j) => {
                let b = &world.bodies[j as usize];
                (a.x - b.x).norm() - a.r - b.r
            }
            Other::Shape(_) => c.sep0 + c.n.dot(&((a.x - a.x0) - c.ub * t)),
        };
        let (bias, mass_scale, impulse_scale) = match soft {
            // Apart: close the gap in this substep and no faster (speculative).
            _ if sep > 0.0 => (sep / h, 1.0, 0.0),
            Some((rate, ms, is)) => ((rate * sep).max(-params.max_push_mps), ms, is),
            None => (0.0, 1.0, 0.0),
        };
        let mut s = Sides::load(world, c);
        // Normal: never pulling.
        let v = s.relative(c);
        let dn = -c.mass_n * mass_scale * (c.n.dot(&v) + bias) - impulse_scale * c.lambda_n;
        let new_n = (c.lambda_n + dn).max(0.0);
        s.push(c, c.n * (new_n - c.lambda_n), Vector3::zeros());
        c.lambda_n = new_n;
        // Friction: in the tangent plane, within the cone.
        let v = s.relative(c);
        let vt = v - c.n * c.n.dot(&v);
        let mut ft = c.lambda_t - vt * c.mass_t;
        let limit = c.friction * c.lambda_n;
        let norm = ft.norm();
        if norm > limit {
            ft *= limit / norm;
        }
        s.push(c, ft - c.lambda_t, Vector3::zeros());
        c.lambda_t = ft;
        // Rolling resistance.
        let mut roll = c.lambda_roll - (s.wa - s.wb) * c.mass_roll;
        let limit = params.rolling_resistance * c.roll_arm * c.lambda_n;
        let norm = roll.norm();
        if norm > limit {
            roll *= limit / norm;
        }
        s.push(c, Vector3::zeros(), roll - c.lambda_roll);
        c.lambda_roll = roll;
        s.store(world, c, references);
    }
}
