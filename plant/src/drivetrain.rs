//! Engine, torque converter (or hydrostatic drive), gears, brake, tyres: the force
//! that pushes the machine into the pile, and the machine's motion along the ground.
//!
//! Tractive force at the wheels follows a converter-like characteristic: greatest at
//! stall, falling linearly to zero at the gear's top speed, and scaling with the
//! square of engine speed (a converter's absorbed torque goes as speed squared).
//! The service brake is applied through the inching circuit: its force capacity is
//! subtracted from the tractive force while the engine drives the wheels, and acts
//! as Coulomb friction otherwise. What the tyres can transmit is limited by each
//! axle's load times the floor's friction coefficient (rigid driveline: the limits
//! add); above it the wheels slip and transmit only the sliding friction.
//!
//! The pile, when it gives resistance laws, is an elastic-plastic contact: the muck in
//! front of the bucket and the tyres compress elastically (`pile_stiffness`, in
//! series) up to the pile's static resistance, beyond which the material flows and
//! the bucket penetrates. The compression is state: take the thrust away (neutral,
//! brake off) and the machine springs back off the pile; drive in again and it meets
//! the pile with momentum, the force overshooting its static value. A measured
//! reaction (the rock pile) keeps the Coulomb form: its elasticity is in its world.

use serde::{Deserialize, Serialize};

use crate::check;
use crate::command::Gear;
use crate::error::ParamError;

/// Engine speed range; the throttle sets speed linearly between idle and maximum.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EngineParams {
    /// Idle speed [rad/s].
    pub idle_speed_rad_s: f64,
    /// Governed maximum speed at full throttle [rad/s].
    pub max_speed_rad_s: f64,
}

impl EngineParams {
    /// Engine speed for a throttle in [0, 1] [rad/s].
    #[inline]
    pub fn speed(&self, throttle: f64) -> f64 {
        self.idle_speed_rad_s + throttle * (self.max_speed_rad_s - self.idle_speed_rad_s)
    }

    /// Checks ranges.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        check::positive(&check::path(prefix, "idle_speed_rad_s"), self.idle_speed_rad_s, 1000.0)?;
        check::positive(&check::path(prefix, "max_speed_rad_s"), self.max_speed_rad_s, 1000.0)?;
        check::less(
            &check::path(prefix, "idle_speed_rad_s"),
            self.idle_speed_rad_s,
            &check::path(prefix, "max_speed_rad_s"),
            self.max_speed_rad_s,
        )
    }
}

/// One gear's tractive characteristic at full engine speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GearParams {
    /// Tractive force at stall (zero ground speed) [N].
    pub stall_force_n: f64,
    /// Ground speed at which tractive force falls to zero [m/s].
    pub max_speed_mps: f64,
}

/// Drivetrain parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DrivetrainParams {
    /// Forward gears, first gear first.
    pub forward_gears: Vec<GearParams>,
    /// The reverse gear.
    pub reverse_gear: GearParams,
    /// Brake force capacity at brake command 1 [N].
    pub brake_force_max_n: f64,
    /// Longitudinal stiffness of all tyres together: with the pile's own, how far the
    /// machine springs back when its thrust into the pile goes [N/m].
    #[serde(default = "default_tyre_stiffness")]
    pub tyre_stiffness_n_per_m: f64,
}

fn default_tyre_stiffness() -> f64 {
    1e6
}

impl DrivetrainParams {
    /// Checks ranges.
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        if self.forward_gears.is_empty() || self.forward_gears.len() > 8 {
            return Err(ParamError {
                field: check::path(prefix, "forward_gears"),
                value: format!("{} gears", self.forward_gears.len()),
                allowed: "1 to 8 gears".into(),
            });
        }
        for (i, g) in self.forward_gears.iter().chain(std::iter::once(&self.reverse_gear)).enumerate() {
            let p = if i < self.forward_gears.len() {
                check::path(prefix, &format!("forward_gears[{i}]"))
            } else {
                check::path(prefix, "reverse_gear")
            };
            check::positive(&check::path(&p, "stall_force_n"), g.stall_force_n, 1e7)?;
            check::positive(&check::path(&p, "max_speed_mps"), g.max_speed_mps, 20.0)?;
        }
        check::range(&check::path(prefix, "brake_force_max_n"), self.brake_force_max_n, 0.0, 1e7)?;
        check::range(&check::path(prefix, "tyre_stiffness_n_per_m"), self.tyre_stiffness_n_per_m, 1e4, 1e9)
    }

    /// Signed tractive force the engine delivers at the wheels [N] (before brake and traction).
    #[inline]
    pub fn engine_force(&self, gear: Gear, engine_speed_ratio: f64, wheel_speed: f64) -> f64 {
        let (g, sign) = match gear {
            Gear::Neutral => return 0.0,
            Gear::Forward(n) => (&self.forward_gears[(n as usize).saturating_sub(1)], 1.0),
            Gear::Reverse => (&self.reverse_gear, -1.0),
        };
        let v_top = g.max_speed_mps * engine_speed_ratio;
        let along = sign * wheel_speed;
        let f = g.stall_force_n * engine_speed_ratio * engine_speed_ratio * (1.0 - along / v_top);
        sign * f.clamp(-0.2 * g.stall_force_n, g.stall_force_n)
    }

    /// Wheel speed at which the converter delivers `force` [m/s]: how fast slipping wheels spin.
    #[inline]
    pub fn converter_speed(&self, gear: Gear, engine_speed_ratio: f64, force: f64) -> f64 {
        let (g, sign) = match gear {
            Gear::Neutral => return 0.0,
            Gear::Forward(n) => (&self.forward_gears[(n as usize).saturating_sub(1)], 1.0),
            Gear::Reverse => (&self.reverse_gear, -1.0),
        };
        let full = g.stall_force_n * engine_speed_ratio * engine_speed_ratio;
        if full <= 0.0 {
            return 0.0;
        }
        sign * g.max_speed_mps * engine_speed_ratio * (1.0 - (sign * force / full).clamp(0.0, 1.0))
    }
}

/// Forces acting on the machine along the ground in one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundForces {
    /// Engine force at the wheels after the brake, before the traction limit [N].
    pub wheel_force: f64,
    /// Brake force capacity [N].
    pub brake_capacity: f64,
    /// Peak traction available from both axles [N].
    pub traction_peak: f64,
    /// Sliding traction once the wheels slip [N].
    pub traction_slide: f64,
    /// Rolling resistance magnitude [N].
    pub rolling: f64,
    /// Static resistance of the pile to forward motion of the bucket [N].
    pub pile_static: f64,
    /// Rate resistance of the pile to forward motion [N s/m].
    pub pile_damping: f64,
    /// Friction of the bucket on the floor [N].
    pub floor_friction: f64,
    /// Total mass being moved (machine and payload) [kg].
    pub mass: f64,
    /// Stiffness of the elastic contact with the pile, tyres included [N/m]; 0 for a
    /// rigid (Coulomb) contact.
    pub pile_stiffness: f64,
}

/// Damping ratio of the elastic contact with the pile [-]. Estimate: granular
/// material dissipates most of a rebound within a couple of oscillations.
const CONTACT_DAMPING_RATIO: f64 = 0.3;
/// Widest gap to the pile the contact keeps track of while the lip is in the pile [m].
const MAX_GAP_M: f64 = 0.5;

/// Result of one drive step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveStep {
    /// New ground speed [m/s].
    pub speed: f64,
    /// Force the pile exerts back on the bucket along -x [N] (>= 0).
    pub pile_force: f64,
    /// Force transmitted by the tyres to the ground [N].
    pub traction_force: f64,
    /// True when the tyres slip.
    pub slipping: bool,
    /// Elastic compression of the contact with the pile after the step [m].
    pub compression_m: f64,
}

/// Advances the ground speed by `dt`: against the pile's elastic-plastic contact when
/// it has a stiffness (`compression_m` its state), else against Coulomb resistances.
#[inline]
pub fn advance(f: &GroundForces, speed: f64, compression_m: f64, dt: f64) -> DriveStep {
    if f.pile_stiffness > 0.0 { advance_elastic(f, speed, compression_m, dt) } else { advance_rigid(f, speed, dt) }
}

/// The elastic-plastic contact: the pile pushes with its compression (and a contact
/// damper), never more than its static resistance plus the rate term, never pulls.
fn advance_elastic(f: &GroundForces, speed: f64, compression: f64, dt: f64) -> DriveStep {
    let slipping = f.wheel_force.abs() > f.traction_peak;
    let traction = if slipping { f.wheel_force.signum() * f.traction_slide } else { f.wheel_force };
    let in_contact = f.pile_static > 0.0;
    let limit = f.pile_static + f.pile_damping * speed.max(0.0);
    let damper = 2.0 * CONTACT_DAMPING_RATIO * (f.pile_stiffness * f.mass).sqrt();
    let pile_force =
        if in_contact && compression > 0.0 { (f.pile_stiffness * compression + damper * speed).clamp(0.0, limit) } else { 0.0 };
    let net = traction - pile_force;
    // The brake holds or opposes motion unless the engine drives (then it is in the inching).
    let brake = if traction == 0.0 { f.brake_capacity } else { 0.0 };
    let v = if speed == 0.0 {
        // At rest the floor friction, the brake and the tyres' rolling resistance hold
        // whatever push is within them.
        let hold = f.floor_friction + brake + f.rolling;
        net.signum() * (net.abs() - hold).max(0.0) / f.mass * dt
    } else {
        let dir = speed.signum();
        let brake = if traction * dir > 0.0 { 0.0 } else { dir * f.brake_capacity };
        let v = speed + (net - dir * (f.rolling + f.floor_friction) - brake) / f.mass * dt;
        if v * dir < 0.0 { 0.0 } else { v }
    };
    // The contact compresses with the motion; beyond the static resistance the
    // material flows (the bucket penetrates) and the compression stays at the limit.
    // Springing back past zero opens a gap (negative), closed again by driving in.
    let compression_m = if in_contact { (compression + v * dt).clamp(-MAX_GAP_M, limit / f.pile_stiffness) } else { 0.0 };
    DriveStep { speed: v, pile_force, traction_force: traction, slipping, compression_m }
}

/// Advances the ground speed by `dt` with stick-slip handling of the Coulomb forces.
fn advance_rigid(f: &GroundForces, speed: f64, dt: f64) -> DriveStep {
    // The tyres transmit the wheel force up to the peak traction; beyond it they slip.
    let slipping = f.wheel_force.abs() > f.traction_peak;
    let traction = if slipping { f.wheel_force.signum() * f.traction_slide } else { f.wheel_force };

    if speed == 0.0 {
        // At rest: the pile and the floor hold whatever push they are given, up to
        // their static resistance. Rolling resistance appears only once rolling.
        let forward_hold = f.pile_static + f.floor_friction;
        let backward_hold = f.floor_friction;
        let pile_force = traction.clamp(0.0, f.pile_static);
        if traction > forward_hold {
            let a = (traction - forward_hold - f.rolling) / f.mass;
            let v = (a * dt).max(0.0);
            return DriveStep { speed: v, pile_force, traction_force: traction, slipping, compression_m: 0.0 };
        }
        if traction < -backward_hold {
            let a = (traction + backward_hold + f.rolling) / f.mass;
            let v = (a * dt).min(0.0);
            return DriveStep { speed: v, pile_force: 0.0, traction_force: traction, slipping, compression_m: 0.0 };
        }
        return DriveStep { speed: 0.0, pile_force, traction_force: traction, slipping, compression_m: 0.0 };
    }

    let dir = speed.signum();
    let pile_force = if dir > 0.0 { f.pile_static + f.pile_damping * speed } else { 0.0 };
    let resist = dir * (f.rolling + f.floor_friction) + pile_force;
    // The brake opposes motion when the engine is not driving in the direction of travel.
    let brake = if traction * dir > 0.0 { 0.0 } else { dir * f.brake_capacity };
    let a = (traction - resist - brake) / f.mass;
    let mut v = speed + a * dt;
    if v * dir < 0.0 {
        v = 0.0;
    }
    DriveStep { speed: v, pile_force, traction_force: traction, slipping, compression_m: 0.0 }
}

/// Engine force at the wheels after the inching brake [N].
#[inline]
pub fn wheel_force(engine_force: f64, brake_capacity: f64) -> f64 {
    if engine_force.abs() <= brake_capacity { 0.0 } else { engine_force - engine_force.signum() * brake_capacity }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn forces(wheel: f64, pile: f64) -> GroundForces {
        GroundForces {
            wheel_force: wheel,
            brake_capacity: 0.0,
            traction_peak: 30e3,
            traction_slide: 24e3,
            rolling: 1e3,
            pile_static: pile,
            pile_damping: 0.0,
            floor_friction: 0.0,
            mass: 4000.0,
            pile_stiffness: 0.0,
        }
    }

    #[test]
    fn a_stalled_machine_pushes_the_pile_with_its_tractive_force() {
        let s = advance(&forces(20e3, 50e3), 0.0, 0.0, 0.002);
        assert_eq!(s.speed, 0.0);
        assert_eq!(s.pile_force, 20e3);
    }

    #[test]
    fn wheels_slip_above_peak_traction() {
        let s = advance(&forces(40e3, 100e3), 0.0, 0.0, 0.002);
        assert!(s.slipping);
        assert_eq!(s.pile_force, 24e3);
    }

    /// Steps the elastic contact for `seconds`; returns (speed, pile force, compression).
    fn run(f: &GroundForces, mut v: f64, mut c: f64, seconds: f64) -> (f64, f64, f64) {
        let mut force = 0.0;
        for _ in 0..(seconds / 0.002) as usize {
            let s = advance(f, v, c, 0.002);
            (v, c, force) = (s.speed, s.compression_m, s.pile_force);
        }
        (v, force, c)
    }

    #[test]
    fn an_elastic_pile_holds_the_thrust_springs_back_without_it_and_overshoots_on_reengaging() {
        let pushing = GroundForces { pile_stiffness: 8e5, ..forces(12e3, 30e3) };
        // Stalled against the pile: the contact carries the thrust, compressed by T / k.
        let (v, held, c) = run(&pushing, 0.0, 0.0, 3.0);
        assert!(v.abs() < 1e-3 && (held - 12e3).abs() <= pushing.rolling, "{v} {held}");
        assert!((c - held / 8e5).abs() < 1e-9, "{c}");
        // Neutral, brake off: the machine springs back until the contact lets go.
        let neutral = GroundForces { wheel_force: 0.0, ..pushing };
        let (_, after, c_off) = run(&neutral, 0.0, c, 2.0);
        assert!(after == 0.0 && c_off < 0.0, "{after} {c_off}");
        // Neutral with the brake on: held where it is.
        let braked = GroundForces { brake_capacity: 18e3, ..neutral };
        let (_, kept, _) = run(&braked, 0.0, c, 2.0);
        assert!((kept - held).abs() < 1.0, "{kept}");
        // Forward again from the released contact: the force overshoots the thrust.
        let mut peak: f64 = 0.0;
        let (mut v, mut c2) = (0.0, c_off);
        for _ in 0..1000 {
            let s = advance(&pushing, v, c2, 0.002);
            (v, c2) = (s.speed, s.compression_m);
            peak = peak.max(s.pile_force);
        }
        assert!(peak > 1.2 * held, "peak {peak} vs static {held}");
        // Against a weak pile the material flows: the force never passes its resistance.
        let weak = GroundForces { pile_stiffness: 8e5, ..forces(12e3, 5e3) };
        let (v, f, _) = run(&weak, 0.0, 0.0, 1.0);
        assert!(v > 0.0 && f <= 5e3 + 1e-9, "{v} {f}");
    }

    #[test]
    fn brake_reduces_wheel_force() {
        assert_eq!(wheel_force(30e3, 18e3), 12e3);
        assert_eq!(wheel_force(10e3, 18e3), 0.0);
    }
}
