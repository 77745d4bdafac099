//! A contact solver of the project's own for rigid spheres: the multiscale pile's
//! coarse layer with `coarse_solver = "spheres"` (`sphere_layer`), written to hold
//! over 1,000 bodies faster than rapier3d holds as many hulls.
//!
//! - Dynamic bodies are spheres (`SphereWorld::add_sphere`), with Coulomb friction in
//!   a cone and rolling resistance (the moment at most `rolling_resistance` x radius x
//!   normal force), which stands in for the angularity of real fragments.
//! - A sphere can be frozen (touched, never moved: a pile's far part) and can pass
//!   through chosen shapes (a fragment the bucket holds leaving the continuum's
//!   surface).
//! - They touch each other and static or kinematic shapes (`Shape`): half-spaces
//!   (floor, walls), boxes moved by the caller (a bucket's plates) and a height field
//!   (a continuum's surface). Each shape's reaction, friction included, is measured
//!   from the impulses the solver applied to it (`SphereWorld::reaction`).
//! - The scheme (`solve.rs`) is soft-step sequential impulses (Box2D v3): per
//!   substep gravity, warm start, a soft solve with bias, position integration, and a
//!   relax pass without bias. Contacts are found once a step within `margin` in a
//!   uniform grid (`detect.rs`); impulses carry over between steps by pair.
//! - Deterministic: one thread, contacts in a fixed order, only IEEE-exact operations
//!   (+, -, x, /, sqrt) in the step, so the same world and steps give the same state
//!   bit for bit on any machine. A world is plain data: cloning it is a snapshot.

mod contact;
mod detect;
mod params;
mod shapes;
mod solve;
mod world;

pub use params::SolverParams;
pub use shapes::{HeightField, Shape, ShapeId};
pub use world::{Reaction, SphereWorld};
