//! The pile's hold on the bucket at one instant: where the lip is in the material and
//! how the pile pushes back. The reduced pile gives resistance laws the machine's
//! stick-slip solvers use; a simulated pile (rock fragments) gives the reaction it
//! measured; the multiscale pile gives both (laws for its continuum, the measured
//! reaction of its fragments). The plant matches on `Coupling` once per
//! step (`plant/src/coupling.rs`).

use nalgebra::Vector2;

/// Where the lip is in the pile and how the pile resists it.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Engagement {
    /// True when the lip is inside the pile (or, on a simulated pile, the bucket touches rock).
    pub in_pile: bool,
    /// Height of material above the lip [m].
    pub depth_m: f64,
    /// Horizontal distance of the lip past the pile face at the lip's height [m].
    pub penetration_m: f64,
    /// Friction coefficient of rock on the bucket's steel [-]: the pile's reaction to
    /// penetration has a downward component `tool_friction * penetration force`.
    pub tool_friction: f64,
    /// True when the lip presses on an oversize fragment.
    pub oversize: bool,
    /// How the pile pushes back.
    pub coupling: Coupling,
}

/// How a pile's resistance reaches the machine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Coupling {
    /// Resistance laws (the reduced pile): the plant solves the drive and the bucket
    /// against them.
    Laws(ResistanceLaws),
    /// A reaction the pile measured on the bucket in its last physics step (the rock
    /// pile); the plant applies it as a load, one step behind.
    Measured(Wrench),
    /// Both at once (the multiscale pile): laws for the continuum the lip cuts, and
    /// the reaction its rigid fragments exert, measured.
    Combined(ResistanceLaws, Wrench),
}

impl Default for Coupling {
    fn default() -> Self {
        Coupling::Laws(ResistanceLaws::default())
    }
}

/// The pile's resistance to the bucket as laws: a static (Coulomb) part and a rate part.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ResistanceLaws {
    /// Static resistance to forward motion of the bucket [N].
    pub penetration_resistance_n: f64,
    /// Rate resistance to forward motion [N s/m].
    pub penetration_damping: f64,
    /// Greatest resistance at the lip to curling through the material [N]; the
    /// plant mobilises it with the lip's travel (Dahl model).
    pub curl_resistance_n: f64,
    /// Rate resistance at the lip to curling [N s/m].
    pub curl_damping: f64,
}

/// The reaction of a simulated pile on the bucket, pile frame (x into the pile, z up).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Wrench {
    /// Force on the bucket [N].
    pub force: Vector2<f64>,
    /// Moment on the bucket about the lip, positive from x towards z [N m].
    pub moment_at_lip: f64,
}
