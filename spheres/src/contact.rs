//! A contact between a sphere and another sphere or a shape, for the step it was
//! found in, with its accumulated impulses; and the grid's reusable buffers.

use nalgebra::Vector3;

/// What a contact's sphere touches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Other {
    /// A sphere of higher index.
    Sphere(u32),
    /// A shape.
    Shape(u32),
}

/// One contact of sphere `a`, for the step it was found in.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Contact {
    pub a: u32,
    pub b: Other,
    /// Unit normal, from `b` to `a` [-].
    pub n: Vector3<f64>,
    /// From `a`'s centre to the contact point [m].
    pub ra: Vector3<f64>,
    /// From `b`'s centre (a sphere's) or from the world origin (a shape's) to the
    /// contact point [m].
    pub rb: Vector3<f64>,
    /// Separation at the step's start [m].
    pub sep0: f64,
    /// A shape's material velocity at the contact point [m/s].
    pub ub: Vector3<f64>,
    /// Effective masses: along the normal, in the tangent plane [kg], and about the
    /// rolling axes [kg m^2].
    pub mass_n: f64,
    pub mass_t: f64,
    pub mass_roll: f64,
    /// Radius the rolling moment acts through [m].
    pub roll_arm: f64,
    pub friction: f64,
    /// Accumulated impulses: normal [N s], tangential [N s], rolling [N m s].
    pub lambda_n: f64,
    pub lambda_t: Vector3<f64>,
    pub lambda_roll: Vector3<f64>,
}

impl Contact {
    /// A contact of sphere `a` with `b` along `n` (from `b` to `a`), at offsets `ra`
    /// and `rb`, separated by `sep0`, the other side's material moving at `ub`; `k_n`
    /// and `k_t` are the inverse effective masses along the normal and in the tangent
    /// plane, `inv_i` the two sides' summed inverse inertias. No impulse yet.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        (a, b): (u32, Other),
        n: Vector3<f64>,
        (ra, rb): (Vector3<f64>, Vector3<f64>),
        sep0: f64,
        ub: Vector3<f64>,
        (k_n, k_t, inv_i): (f64, f64, f64),
        roll_arm: f64,
        friction: f64,
    ) -> Self {
        Contact {
            a,
            b,
            n,
            ra,
            rb,
            sep0,
            ub,
            mass_n: 1.0 / k_n,
            mass_t: 1.0 / k_t,
            mass_roll: 1.0 / inv_i,
            roll_arm,
            friction,
            lambda_n: 0.0,
            lambda_t: Vector3::zeros(),
            lambda_roll: Vector3::zeros(),
        }
    }

    /// The pair's key: contacts are kept sorted by it.
    pub fn key(&self) -> (u32, Other) {
        (self.a, self.b)
    }
}

/// The grid's workspace, kept between steps to reuse its buffers.
#[derive(Debug, Clone, Default)]
pub(crate) struct Grid {
    /// Where each cell's run of `order` starts (one past the end: the next's).
    pub start: Vec<u32>,
    /// Sphere indices sorted by cell.
    pub order: Vec<u32>,
    /// Each sphere's cell.
    pub cells: Vec<u32>,
    /// Where the counting sort puts each cell's next sphere.
    pub fill: Vec<u32>,
    /// One sphere's contacts while they are found.
    pub partners: Vec<Contact>,
}
