//! A machine's parameters: body, linkage, bucket, hydraulics, drivetrain, sensors and
//! weighing calibration. Presets live in `machine_presets`.

use serde::{Deserialize, Serialize};

use crate::bucket::BucketParams;
use crate::check;
use crate::drivetrain::{DrivetrainParams, EngineParams};
use crate::error::ParamError;
use crate::hydraulic_cylinder::CylinderParams;
use crate::hydraulic_valve::ValveParams;
use crate::linkage::LinkageParams;
use crate::sensors::SensorParams;
use crate::supply::SupplyParams;
use crate::weighing::WeighingParams;

/// Chassis mass distribution (everything but the boom and bucket).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyParams {
    /// Mass of the machine without boom and bucket [kg].
    pub mass_kg: f64,
    /// Centre of mass, x in the machine frame (negative: behind the front axle) [m].
    pub cg_x_m: f64,
    /// Front axle to rear axle [m].
    pub wheelbase_m: f64,
    /// Boom (with linkage and bucket cylinder) mass [kg].
    pub boom_mass_kg: f64,
    /// Empty bucket mass [kg].
    pub bucket_mass_kg: f64,
}

/// Everything fixed about one machine.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MachineParams {
    /// Name of the machine.
    pub name: String,
    /// Chassis and masses.
    pub body: BodyParams,
    /// Boom and bucket geometry.
    pub linkage: LinkageParams,
    /// Bucket capacity.
    pub bucket: BucketParams,
    /// Boom cylinder(s).
    pub boom_cylinder: CylinderParams,
    /// Bucket cylinder(s).
    pub bucket_cylinder: CylinderParams,
    /// Boom valve section.
    pub boom_valve: ValveParams,
    /// Bucket valve section.
    pub bucket_valve: ValveParams,
    /// Hydraulic supply.
    pub supply: SupplyParams,
    /// Return line (tank) pressure [Pa].
    pub tank_pressure_pa: f64,
    /// Engine speeds.
    pub engine: EngineParams,
    /// Gears and brake.
    pub drivetrain: DrivetrainParams,
    /// Sensors.
    pub sensors: SensorParams,
    /// Weighing calibration.
    pub weighing: WeighingParams,
}

impl MachineParams {
    /// Total operating mass [kg].
    #[inline]
    pub fn total_mass(&self) -> f64 {
        self.body.mass_kg + self.body.boom_mass_kg + self.body.bucket_mass_kg
    }

    /// The bucket's floor, lip to heel [m].
    pub fn bucket_floor_length(&self) -> f64 {
        (nalgebra::Vector2::from(self.linkage.lip_m) - nalgebra::Vector2::from(self.linkage.heel_m)).norm()
    }

    /// Checks every field; `prefix` is the dotted path (e.g. `machine`).
    pub fn validate(&self, prefix: &str) -> Result<(), ParamError> {
        let p = |f: &str| check::path(prefix, f);
        let b = |f: &str| check::path(&p("body"), f);
        check::positive(&b("mass_kg"), self.body.mass_kg, 1e6)?;
        check::range(&b("cg_x_m"), self.body.cg_x_m, -self.body.wheelbase_m, 0.0)?;
        check::positive(&b("wheelbase_m"), self.body.wheelbase_m, 20.0)?;
        check::positive(&b("boom_mass_kg"), self.body.boom_mass_kg, 1e5)?;
        check::positive(&b("bucket_mass_kg"), self.body.bucket_mass_kg, 1e5)?;
        self.boom_cylinder.validate(&p("boom_cylinder"))?;
        self.bucket_cylinder.validate(&p("bucket_cylinder"))?;
        self.linkage.validate(&p("linkage"), self.boom_cylinder.stroke_m, self.bucket_cylinder.stroke_m)?;
        self.bucket.validate(&p("bucket"))?;
        self.bucket.validate_profile(&p("bucket"), self.bucket_floor_length())?;
        self.boom_valve.validate(&p("boom_valve"))?;
        self.bucket_valve.validate(&p("bucket_valve"))?;
        self.supply.validate(&p("supply"))?;
        check::range(&p("tank_pressure_pa"), self.tank_pressure_pa, 0.0, 5e6)?;
        for (name, c) in [("boom_cylinder", &self.boom_cylinder), ("bucket_cylinder", &self.bucket_cylinder)] {
            if c.port_relief_pa < self.supply.max_pressure() {
                return Err(ParamError {
                    field: check::path(&p(name), "port_relief_pa"),
                    value: format!("{}", c.port_relief_pa),
                    allowed: format!("at least the supply pressure {}", self.supply.max_pressure()),
                });
            }
        }
        self.engine.validate(&p("engine"))?;
        self.drivetrain.validate(&p("drivetrain"))?;
        self.sensors.validate(&p("sensors"))?;
        self.weighing.validate(&p("weighing"), self.boom_cylinder.stroke_m, self.bucket_cylinder.stroke_m)
    }
}
