//! A world of rigid spheres and the shapes they touch: the state `SolverParams`
//! steps. Plain data, so a clone is a snapshot.

use nalgebra::{Matrix3, Vector3};

use super::contact::{Contact, Grid, Other};
use super::shapes::{Shape, ShapeId};
use loader_gym_params::ParamError;
use loader_gym_params::check;

/// One sphere's state and the inverses the solver needs (a frozen sphere's are 0).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Body {
    /// Centre [m].
    pub x: Vector3<f64>,
    /// Velocity [m/s].
    pub v: Vector3<f64>,
    /// Angular velocity [rad/s].
    pub w: Vector3<f64>,
    /// Centre at the start of the step [m].
    pub x0: Vector3<f64>,
    /// Radius [m].
    pub r: f64,
    /// 1 / mass [1/kg].
    pub inv_m: f64,
    /// 1 / moment of inertia about the centre [1/(kg m^2)].
    pub inv_i: f64,
}

impl Body {
    /// Frozen: fixed in place, touched but never moved.
    pub fn frozen(&self) -> bool {
        self.inv_m == 0.0
    }
}

/// What the solver reads of a sphere only when it finds contacts.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Traits {
    /// Friction with other spheres (a pair takes the mean of its two) [-].
    pub friction: f64,
    /// Density [kg/m^3].
    pub density: f64,
    /// Shapes (by index, below 64) this sphere passes through.
    pub ignores: u64,
}

/// What a shape felt from the spheres over the last step: force [N] and moment
/// about its reference point (a box's centre, else the origin) [N m], friction
/// included.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Reaction {
    /// Force on the shape [N].
    pub force: Vector3<f64>,
    /// Moment on the shape about its reference point [N m].
    pub moment: Vector3<f64>,
}

/// Spheres, shapes and the contacts between them.
#[derive(Debug, Clone, Default)]
pub struct SphereWorld {
    pub(crate) bodies: Vec<Body>,
    pub(crate) traits: Vec<Traits>,
    pub(crate) shapes: Vec<Shape>,
    /// Impulse on each shape over the current step: linear [N s], angular [N m s].
    pub(crate) shape_impulse: Vec<(Vector3<f64>, Vector3<f64>)>,
    pub(crate) reactions: Vec<Reaction>,
    /// This step's contacts, sorted by (sphere, other); their impulses warm the next.
    pub(crate) contacts: Vec<Contact>,
    pub(crate) grid: Grid,
}

impl SphereWorld {
    /// An empty world.
    pub fn new() -> Self {
        SphereWorld::default()
    }

    /// Adds a sphere at rest at `centre` of `radius_m`, `density_kg_m3` and
    /// `friction`; returns its index.
    pub fn add_sphere(&mut self, centre: [f64; 3], radius_m: f64, density_kg_m3: f64, friction: f64) -> Result<usize, ParamError> {
        let i = self.bodies.len();
        let field = |f: &str| format!("spheres[{i}].{f}");
        for (k, c) in centre.iter().enumerate() {
            check::range(&field(&format!("centre[{k}]")), *c, -1e4, 1e4)?;
        }
        check::positive(&field("radius_m"), radius_m, 10.0)?;
        check::positive(&field("density_kg_m3"), density_kg_m3, 1e5)?;
        check::range(&field("friction"), friction, 0.0, 2.0)?;
        let m = density_kg_m3 * 4.0 / 3.0 * std::f64::consts::PI * radius_m.powi(3);
        let x = Vector3::from(centre);
        self.bodies.push(Body {
            x,
            v: Vector3::zeros(),
            w: Vector3::zeros(),
            x0: x,
            r: radius_m,
            inv_m: 1.0 / m,
            inv_i: 1.0 / (0.4 * m * radius_m * radius_m),
        });
        self.traits.push(Traits { friction, density: density_kg_m3, ignores: 0 });
        Ok(i)
    }

    /// Sets sphere `i`'s density [kg/m^3] (its mass and inertia follow; a frozen
    /// sphere stays frozen).
    pub fn set_density(&mut self, i: usize, density_kg_m3: f64) -> Result<(), ParamError> {
        check::positive(&format!("spheres[{i}].density_kg_m3"), density_kg_m3, 1e5)?;
        let b = self.body_mut(i)?;
        if !b.frozen() {
            let m = density_kg_m3 * 4.0 / 3.0 * std::f64::consts::PI * b.r.powi(3);
            (b.inv_m, b.inv_i) = (1.0 / m, 1.0 / (0.4 * m * b.r * b.r));
        }
        self.traits[i].density = density_kg_m3;
        Ok(())
    }

    /// Sets sphere `i`'s friction with other spheres [-].
    pub fn set_friction(&mut self, i: usize, friction: f64) -> Result<(), ParamError> {
        check::range(&format!("spheres[{i}].friction"), friction, 0.0, 2.0)?;
        self.body_mut(i)?;
        self.traits[i].friction = friction;
        Ok(())
    }

    /// Fixes sphere `i` where it is: it stops, and spheres touch it as they would a
    /// shape. (A pile's far part, where no bucket digs.)
    pub fn freeze(&mut self, i: usize) -> Result<(), ParamError> {
        let b = self.body_mut(i)?;
        (b.inv_m, b.inv_i, b.v, b.w) = (0.0, 0.0, Vector3::zeros(), Vector3::zeros());
        Ok(())
    }

    /// Whether sphere `i` is frozen.
    pub fn is_frozen(&self, i: usize) -> bool {
        self.bodies[i].frozen()
    }

    /// Lets sphere `i` pass through shape `id` (`ignore`), or touch it again. Shapes
    /// from index 64 on are always touched.
    pub fn set_ignores(&mut self, i: usize, id: ShapeId, ignore: bool) -> Result<(), ParamError> {
        if id.0 >= 64 || id.0 >= self.shapes.len() {
            return Err(ParamError {
                field: format!("spheres[{i}].ignores"),
                value: format!("shapes[{}]", id.0),
                allowed: match self.shapes.len().min(64) {
                    0 => "a shape's id (the world has none yet)".into(),
                    n => format!("a shape of index 0 to {}", n - 1),
                },
            });
        }
        self.body_mut(i)?;
        let t = &mut self.traits[i];
        let bit = 1u64 << id.0;
        t.ignores = if ignore { t.ignores | bit } else { t.ignores & !bit };
        Ok(())
    }

    /// The spheres that pressed on shape `id` in the last step (a normal impulse in
    /// its last substep), each once, in index order.
    pub fn touching(&self, id: ShapeId) -> Vec<usize> {
        let other = Other::Shape(id.0 as u32);
        let mut out: Vec<usize> = self.contacts.iter().filter(|c| c.b == other && c.lambda_n > 0.0).map(|c| c.a as usize).collect();
        out.dedup();
        out
    }

    /// For each sphere, whether it pressed on any of the shapes `ids` in the last step
    /// (as `touching`, in one pass over the contacts).
    pub fn pressed_by(&self, ids: &[ShapeId]) -> Vec<bool> {
        let mut pressed = vec![false; self.bodies.len()];
        for c in self.contacts.iter().filter(|c| c.lambda_n > 0.0) {
            if let Other::Shape(k) = c.b
                && ids.contains(&ShapeId(k as usize))
            {
                pressed[c.a as usize] = true;
            }
        }
        pressed
    }

    fn body_mut(&mut self, i: usize) -> Result<&mut Body, ParamError> {
        let n = self.bodies.len();
        self.bodies.get_mut(i).ok_or_else(|| ParamError {
            field: "spheres".into(),
            value: i.to_string(),
            allowed: format!("an index of 0 to {}", n.saturating_sub(1)),
        })
    }

    /// Adds a shape; returns its id.
    pub fn add_shape(&mut self, shape: Shape) -> Result<ShapeId, ParamError> {
        let k = self.shapes.len();
        let field = |f: &str| format!("shapes[{k}].{f}");
        check::range(&field("friction"), shape.friction(), 0.0, 2.0)?;
        match &shape {
            Shape::HalfSpace { point, normal, .. } => {
                check_vector(&field("point"), point)?;
                check::range(&field("normal (its length)"), normal.norm(), 1.0 - 1e-9, 1.0 + 1e-9)?;
            }
            Shape::Box { centre, half, rotation, velocity, angular_velocity, .. } => {
                check_vector(&field("centre"), centre)?;
                check_vector(&field("velocity"), velocity)?;
                check_vector(&field("angular_velocity"), angular_velocity)?;
                for a in 0..3 {
                    check::positive(&field(&format!("half[{a}]")), half[a], 100.0)?;
                }
                let orthonormal = (rotation.transpose() * rotation - Matrix3::identity()).abs().max();
                check::range(&field("rotation (its deviation from orthonormal)"), orthonormal, 0.0, 1e-9)?;
            }
            Shape::HeightField(h) => {
                check_vector(&field("origin"), &Vector3::new(h.origin[0], h.origin[1], 0.0))?;
                for (k, z) in h.heights.iter().enumerate() {
                    check::range(&field(&format!("heights[{k}]")), *z, -1e4, 1e4)?;
                }
                check::range(&field("nodes[0]"), h.nodes[0] as f64, 2.0, 1e6)?;
                check::range(&field("nodes[1]"), h.nodes[1] as f64, 2.0, 1e6)?;
                check::positive(&field("spacing_m"), h.spacing_m, 100.0)?;
                let want = (h.nodes[0] * h.nodes[1]) as f64;
                check::range(&field("heights (their count)"), h.heights.len() as f64, want, want)?;
            }
        }
        self.shapes.push(shape);
        self.shape_impulse.push((Vector3::zeros(), Vector3::zeros()));
        self.reactions.push(Reaction::default());
        Ok(ShapeId(k))
    }

    /// Sets shape `id`'s friction with spheres [-].
    pub fn set_shape_friction(&mut self, id: ShapeId, friction: f64) -> Result<(), ParamError> {
        check::range(&format!("shapes[{}].friction", id.0), friction, 0.0, 2.0)?;
        match self.shapes.get_mut(id.0) {
            Some(Shape::HalfSpace { friction: f, .. } | Shape::Box { friction: f, .. }) => *f = friction,
            Some(Shape::HeightField(h)) => h.friction = friction,
            None => {
                return Err(ParamError {
                    field: "shapes".into(),
                    value: id.0.to_string(),
                    allowed: format!("an index of 0 to {}", self.shapes.len().saturating_sub(1)),
                });
            }
        }
        Ok(())
    }

    /// Places box `id` at `centre` and `rotation`, moving at `velocity` and
    /// `angular_velocity` through the next step (a kinematic body: spheres push on it
    /// and it does not give). Errors for a shape that is not a box, a value that is
    /// not finite or beyond 1e4 (m, m/s, rad/s), or a rotation that is not one.
    pub fn move_box(
        &mut self,
        id: ShapeId,
        centre: Vector3<f64>,
        rotation: Matrix3<f64>,
        velocity: Vector3<f64>,
        angular_velocity: Vector3<f64>,
    ) -> Result<(), ParamError> {
        let field = |f: &str| format!("shapes[{}].{f}", id.0);
        check_vector(&field("centre"), &centre)?;
        check_vector(&field("velocity"), &velocity)?;
        check_vector(&field("angular_velocity"), &angular_velocity)?;
        let orthonormal = (rotation.transpose() * rotation - Matrix3::identity()).abs().max();
        check::range(&field("rotation (its deviation from orthonormal)"), orthonormal, 0.0, 1e-9)?;
        match self.shapes.get_mut(id.0) {
            Some(Shape::Box { centre: c, rotation: r, velocity: v, angular_velocity: w, .. }) => {
                (*c, *r, *v, *w) = (centre, rotation, velocity, angular_velocity);
                Ok(())
            }
            _ => Err(ParamError { field: format!("shapes[{}]", id.0), value: "not a box".into(), allowed: "the id of a box".into() }),
        }
    }

    /// Replaces the heights of height field `id` (same grid). Errors for a shape that is
    /// not a height field, or heights of another count.
    pub fn set_heights(&mut self, id: ShapeId, heights: &[f64]) -> Result<(), ParamError> {
        match self.shapes.get_mut(id.0) {
            Some(Shape::HeightField(h)) if h.heights.len() == heights.len() => {
                for (k, z) in heights.iter().enumerate() {
                    check::range(&format!("shapes[{}].heights[{k}]", id.0), *z, -1e4, 1e4)?;
                }
                h.heights.copy_from_slice(heights);
                Ok(())
            }
            _ => Err(ParamError {
                field: format!("shapes[{}]", id.0),
                value: format!("{} heights", heights.len()),
                allowed: "a height field's id and one height per node".into(),
            }),
        }
    }

    /// Number of spheres.
    pub fn len(&self) -> usize {
        self.bodies.len()
    }

    /// True when there are no spheres.
    pub fn is_empty(&self) -> bool {
        self.bodies.is_empty()
    }

    /// Sphere `i`'s centre [m].
    pub fn position(&self, i: usize) -> Vector3<f64> {
        self.bodies[i].x
    }

    /// Sphere `i`'s velocity [m/s].
    pub fn velocity(&self, i: usize) -> Vector3<f64> {
        self.bodies[i].v
    }

    /// Sphere `i`'s angular velocity [rad/s].
    pub fn angular_velocity(&self, i: usize) -> Vector3<f64> {
        self.bodies[i].w
    }

    /// Sphere `i`'s radius [m] and mass [kg] (from its density: a frozen sphere's too).
    pub fn radius_and_mass(&self, i: usize) -> (f64, f64) {
        let r = self.bodies[i].r;
        (r, self.traits[i].density * std::f64::consts::PI / 6.0 * (2.0 * r).powi(3))
    }

    /// Spheres that are not frozen.
    pub fn moving_count(&self) -> usize {
        self.bodies.iter().filter(|b| !b.frozen()).count()
    }

    /// Largest sphere speed [m/s].
    pub fn max_speed(&self) -> f64 {
        self.bodies.iter().map(|b| b.v.norm()).fold(0.0, f64::max)
    }

    /// What shape `id` felt over the last step.
    pub fn reaction(&self, id: ShapeId) -> Reaction {
        self.reactions[id.0]
    }

    /// Contacts found at the start of the last step.
    pub fn contact_count(&self) -> usize {
        self.contacts.len()
    }

    /// The shapes.
    pub fn shapes(&self) -> &[Shape] {
        &self.shapes
    }
}

/// Checks each component of `v` is finite and within 1e4 (m, m/s or rad/s).
fn check_vector(field: &str, v: &Vector3<f64>) -> Result<(), ParamError> {
    for k in 0..3 {
        check::range(&format!("{field}[{k}]"), v[k], -1e4, 1e4)?;
    }
    Ok(())
}
