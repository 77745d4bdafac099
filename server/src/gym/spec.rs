//! Observation and action spaces: every component with name, unit and bounds.

use loader_gym_plant::{MachineParams, Readings};

use crate::gym::config::Task;

/// One component of a space.
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    /// Name.
    pub name: &'static str,
    /// Unit.
    pub unit: &'static str,
    /// Lower bound.
    pub low: f64,
    /// Upper bound.
    pub high: f64,
}

/// Observation names, in their default order.
pub const OBSERVATIONS: [&str; 14] = [
    "time",
    "time_since_entry",
    "boom_extension",
    "bucket_extension",
    "boom_angle",
    "boom_cap_pressure",
    "boom_rod_pressure",
    "bucket_cap_pressure",
    "bucket_rod_pressure",
    "boom_force",
    "bucket_force",
    "wheel_speed",
    "engine_speed",
    "payload_estimate",
];

/// Every observation component for a machine (bounds hold every reading: values
/// are clipped into them, which only sensor noise at the extremes can need).
pub fn observation_components(m: &MachineParams, time_limit_s: f64) -> Vec<Component> {
    let p_max = 1.2 * m.boom_cylinder.port_relief_pa.max(m.bucket_cylinder.port_relief_pa);
    let f_boom = 1.5 * m.sensors.force_scale * m.boom_cylinder.cap_area() * m.boom_cylinder.port_relief_pa;
    let f_bucket = 1.5 * m.sensors.force_scale * m.bucket_cylinder.cap_area() * m.bucket_cylinder.port_relief_pa;
    let force_unit = if m.sensors.force_scale == 1.0 { "N" } else { "N (vehicle units)" };
    let v_max =
        m.drivetrain.forward_gears.iter().chain(std::iter::once(&m.drivetrain.reverse_gear)).map(|g| g.max_speed_mps).fold(0.0, f64::max)
            * 2.0;
    let c = |name, unit, low, high| Component { name, unit, low, high };
    vec![
        c("time", "s", 0.0, time_limit_s + 10.0),
        c("time_since_entry", "s", 0.0, time_limit_s + 10.0),
        c("boom_extension", "m", -0.05, m.boom_cylinder.stroke_m + 0.05),
        c("bucket_extension", "m", -0.05, m.bucket_cylinder.stroke_m + 0.05),
        c("boom_angle", "rad", -std::f64::consts::PI, std::f64::consts::PI),
        c("boom_cap_pressure", "Pa", -p_max, p_max),
        c("boom_rod_pressure", "Pa", -p_max, p_max),
        c("bucket_cap_pressure", "Pa", -p_max, p_max),
        c("bucket_rod_pressure", "Pa", -p_max, p_max),
        c("boom_force", force_unit, -f_boom, f_boom),
        c("bucket_force", force_unit, -f_bucket, f_bucket),
        c("wheel_speed", "m/s", -v_max, v_max),
        c("engine_speed", "rad/s", 0.0, 1.1 * m.engine.max_speed_rad_s),
        c("payload_estimate", "kg", -1e5, 1e5),
    ]
}

/// The value of observation `index` (into `OBSERVATIONS`).
pub fn observation_value(index: usize, r: &Readings, since_entry: f64) -> f64 {
    match index {
        0 => r.time_s,
        1 => since_entry,
        2 => r.boom_extension_m,
        3 => r.bucket_extension_m,
        4 => r.boom_angle_rad,
        5 => r.boom_cap_pa,
        6 => r.boom_rod_pa,
        7 => r.bucket_cap_pa,
        8 => r.bucket_rod_pa,
        9 => r.boom_force,
        10 => r.bucket_force,
        11 => r.wheel_speed_mps,
        12 => r.engine_speed_rad_s,
        _ => r.payload_estimate_kg,
    }
}

/// The action components of a task.
pub fn action_components(task: Task, agent_commands_boom: bool) -> Vec<Component> {
    let c = |name, unit| Component { name, unit, low: -1.0, high: 1.0 };
    match task {
        Task::Dig if agent_commands_boom => vec![c("boom_valve", "-"), c("bucket_valve", "-")],
        Task::Dig => vec![c("bucket_valve", "-")],
        Task::Full => vec![c("boom_valve", "-"), c("bucket_valve", "-"), c("throttle", "-"), c("brake", "-"), c("gear", "-")],
    }
}
