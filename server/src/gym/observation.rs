//! The observation table: every component an env can observe, with its name, unit,
//! bounds and how to read it from the sensors, in one row each. Bounds hold every
//! reading (values are clipped into them, which only sensor noise at the extremes
//! can need).

use loader_gym_plant::{MachineParams, Readings};

use crate::gym::space::Component;

/// Scales a machine's bounds are built from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scales {
    /// The episode's time limit [s].
    pub time_limit_s: f64,
    /// Largest pressure either cylinder can see [Pa].
    pub pressure_pa: f64,
    /// Largest sensed boom force [sensed units].
    pub boom_force: f64,
    /// Largest sensed bucket force [sensed units].
    pub bucket_force: f64,
    /// Largest wheel speed [m/s].
    pub speed_mps: f64,
    /// Boom and bucket cylinder strokes [m].
    pub strokes_m: (f64, f64),
    /// Governed engine speed [rad/s].
    pub engine_rad_s: f64,
    /// True when the sensed force is physical (N), false in vehicle units.
    pub physical_force: bool,
}

impl Scales {
    /// The scales of a machine and time limit.
    pub fn of(m: &MachineParams, time_limit_s: f64) -> Self {
        let relief = m.boom_cylinder.port_relief_pa.max(m.bucket_cylinder.port_relief_pa);
        let gears = m.drivetrain.forward_gears.iter().chain(std::iter::once(&m.drivetrain.reverse_gear));
        Scales {
            time_limit_s,
            pressure_pa: 1.2 * relief,
            boom_force: 1.5 * m.sensors.force_scale * m.boom_cylinder.cap_area() * m.boom_cylinder.port_relief_pa,
            bucket_force: 1.5 * m.sensors.force_scale * m.bucket_cylinder.cap_area() * m.bucket_cylinder.port_relief_pa,
            speed_mps: gears.map(|g| g.max_speed_mps).fold(0.0, f64::max) * 2.0,
            strokes_m: (m.boom_cylinder.stroke_m, m.bucket_cylinder.stroke_m),
            engine_rad_s: m.engine.max_speed_rad_s,
            physical_force: m.sensors.force_scale == 1.0,
        }
    }
}

/// What an observation is read from: the readings and the time since entry [s].
type Read = fn(&Readings, f64) -> f64;

/// One observable component.
pub struct Observation {
    /// Name, as clients select it.
    pub name: &'static str,
    /// Unit; `None` for a force (N, or N in vehicle units).
    unit: Option<&'static str>,
    /// Bounds for a machine.
    bounds: fn(&Scales) -> (f64, f64),
    /// The value now.
    pub read: Read,
}

impl Observation {
    /// This component of a machine's space.
    pub fn component(&self, s: &Scales) -> Component {
        let (low, high) = (self.bounds)(s);
        let unit = self.unit.unwrap_or(if s.physical_force { "N" } else { "N (vehicle units)" });
        Component { name: self.name, unit, low, high }
    }
}

/// Every observation, in the default order.
pub static OBSERVATIONS: [Observation; 14] = [
    Observation { name: "time", unit: Some("s"), bounds: |s| (0.0, s.time_limit_s + 10.0), read: |r, _| r.time_s },
    Observation { name: "time_since_entry", unit: Some("s"), bounds: |s| (0.0, s.time_limit_s + 10.0), read: |_, since| since },
    Observation { name: "boom_extension", unit: Some("m"), bounds: |s| (-0.05, s.strokes_m.0 + 0.05), read: |r, _| r.boom_extension_m },
    Observation { name: "bucket_extension", unit: Some("m"), bounds: |s| (-0.05, s.strokes_m.1 + 0.05), read: |r, _| r.bucket_extension_m },
    Observation {
        name: "boom_angle",
        unit: Some("rad"),
        bounds: |_| (-std::f64::consts::PI, std::f64::consts::PI),
        read: |r, _| r.boom_angle_rad,
    },
    Observation { name: "boom_cap_pressure", unit: Some("Pa"), bounds: |s| (-s.pressure_pa, s.pressure_pa), read: |r, _| r.boom_cap_pa },
    Observation { name: "boom_rod_pressure", unit: Some("Pa"), bounds: |s| (-s.pressure_pa, s.pressure_pa), read: |r, _| r.boom_rod_pa },
    Observation {
        name: "bucket_cap_pressure",
        unit: Some("Pa"),
        bounds: |s| (-s.pressure_pa, s.pressure_pa),
        read: |r, _| r.bucket_cap_pa,
    },
    Observation {
        name: "bucket_rod_pressure",
        unit: Some("Pa"),
        bounds: |s| (-s.pressure_pa, s.pressure_pa),
        read: |r, _| r.bucket_rod_pa,
    },
    Observation { name: "boom_force", unit: None, bounds: |s| (-s.boom_force, s.boom_force), read: |r, _| r.boom_force },
    Observation { name: "bucket_force", unit: None, bounds: |s| (-s.bucket_force, s.bucket_force), read: |r, _| r.bucket_force },
    Observation { name: "wheel_speed", unit: Some("m/s"), bounds: |s| (-s.speed_mps, s.speed_mps), read: |r, _| r.wheel_speed_mps },
    Observation { name: "engine_speed", unit: Some("rad/s"), bounds: |s| (0.0, 1.1 * s.engine_rad_s), read: |r, _| r.engine_speed_rad_s },
    Observation { name: "payload_estimate", unit: Some("kg"), bounds: |_| (-1e5, 1e5), read: |r, _| r.payload_estimate_kg },
];

/// The index of an observation by name.
pub fn observation_index(name: &str) -> Option<usize> {
    OBSERVATIONS.iter().position(|o| o.name == name)
}

/// Every observation name, in the default order.
pub fn observation_names() -> Vec<&'static str> {
    OBSERVATIONS.iter().map(|o| o.name).collect()
}
