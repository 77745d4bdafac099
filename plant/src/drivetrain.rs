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
        check::range(&check::path(prefix, "brake_force_max_n"), self.brake_force_max_n, 0.0, 1e7)
    }

    /// Signed tractive force the engine delivers at the wheels [N] (before brake and traction).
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
}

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
}

/// Advances the ground speed by `dt` with stick-slip handling of the Coulomb forces.
pub fn advance(f: &GroundForces, speed: f64, dt: f64) -> DriveStep {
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
            return DriveStep { speed: v, pile_force, traction_force: traction, slipping };
        }
        if traction < -backward_hold {
            let a = (traction + backward_hold + f.rolling) / f.mass;
            let v = (a * dt).min(0.0);
            return DriveStep { speed: v, pile_force: 0.0, traction_force: traction, slipping };
        }
        return DriveStep { speed: 0.0, pile_force, traction_force: traction, slipping };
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
    DriveStep { speed: v, pile_force, traction_force: traction, slipping }
}

/// Engine force at the wheels after the inching brake [N].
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
        }
    }

    #[test]
    fn a_stalled_machine_pushes_the_pile_with_its_tractive_force() {
        let s = advance(&forces(20e3, 50e3), 0.0, 0.002);
        assert_eq!(s.speed, 0.0);
        assert_eq!(s.pile_force, 20e3);
    }

    #[test]
    fn wheels_slip_above_peak_traction() {
        let s = advance(&forces(40e3, 100e3), 0.0, 0.002);
        assert!(s.slipping);
        assert_eq!(s.pile_force, 24e3);
    }

    #[test]
    fn brake_reduces_wheel_force() {
        assert_eq!(wheel_force(30e3, 18e3), 12e3);
        assert_eq!(wheel_force(10e3, 18e3), 0.0);
    }
}
