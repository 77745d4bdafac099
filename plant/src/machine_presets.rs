//! Presets for the field study's two machines. Each number says where it comes from:
//! "paper" (the field study as restated in the domain brief), "spec" (public spec
//! sheets of the machine family), or "estimate" with the reason.

use std::f64::consts::FRAC_PI_2;

use crate::bucket::BucketParams;
use crate::drivetrain::{DrivetrainParams, EngineParams, GearParams};
use crate::hydraulic_cylinder::CylinderParams;
use crate::hydraulic_valve::ValveParams;
use crate::linkage::{LinkageParams, TriangleParams};
use crate::machine::{BodyParams, MachineParams};
use crate::sensors::SensorParams;
use crate::supply::SupplyParams;
use crate::weighing::WeighingParams;

/// Names of the machine presets.
pub const MACHINE_PRESETS: [&str; 2] = ["r520s", "st14"];

const RPM: f64 = std::f64::consts::TAU / 60.0;

/// A machine preset by name, or `None`.
pub fn machine_preset(name: &str) -> Option<MachineParams> {
    match name {
        "r520s" => Some(r520s()),
        "st14" => Some(st14()),
        _ => None,
    }
}

/// Kubota R520S, the field study's 1-tonne surface loader.
pub fn r520s() -> MachineParams {
    MachineParams {
        name: "r520s".into(),
        body: BodyParams {
            // Estimate: 4.1 t operating mass of the R520 class less boom and bucket.
            mass_kg: 2920.0,
            // Estimate: puts about half the empty machine's weight on the front axle.
            cg_x_m: -1.25,
            // Estimate: R520-class wheelbase.
            wheelbase_m: 1.9,
            // Estimate: boom with Z-bar, bucket cylinder and coupler; chosen with the
            // bucket mass so that the paper's weighing offset (39 kN) holds.
            boom_mass_kg: 910.0,
            // Estimate: 0.5 m3 general-purpose bucket.
            bucket_mass_kg: 300.0,
        },
        linkage: LinkageParams {
            // Estimate: pivot above and behind the front axle.
            boom_pivot_m: [-0.5, 1.6],
            boom_length_m: 2.1,
            // Estimate: sized so the moment arm at the weighing pose matches the
            // paper's calibration slope (51.8 N/kg).
            boom_triangle: TriangleParams {
                a_m: 1.0,
                b_m: 0.49,
                gamma_offset_rad: FRAC_PI_2,
                angle_at_retracted_rad: (-40f64).to_radians(),
            },
            // Estimate: equivalent single triangle of the bucket linkage, 90 deg of curl.
            bucket_triangle: TriangleParams { a_m: 0.65, b_m: 0.25, gamma_offset_rad: 45f64.to_radians(), angle_at_retracted_rad: 0.0 },
            bucket_pitch_offset_rad: (-2f64).to_radians(),
            lip_m: [0.6, -0.35],
            heel_m: [-0.05, -0.33],
            bucket_cg_m: [0.2, -0.15],
            load_cg_m: [0.25, -0.12],
            boom_cg_fraction: 0.55,
        },
        bucket: BucketParams {
            // Estimate: 1.7 m wide, 0.5 m3 heaped bucket of the 1-tonne class (paper: about 1 t).
            width_m: 1.7,
            heaped_volume_m3: 0.5,
            level_fraction: 0.55,
            full_pitch_rad: 40f64.to_radians(),
            // Estimate: blasted rock heaps about 15 % above the rated capacity.
            fill_factor_max: 1.15,
            opening_height_m: 0.55,
            // Estimate: the resultant of cutting, floor and back-wall pressure acts
            // about 40 % of the way back along the floor.
            pressure_centre_fraction: 0.4,
            profile: None,
        },
        // Estimate: two 75 mm boom cylinders at 21 MPa lift about 185 kN, just above
        // the paper's largest fS in tuning (the Case 2 target, 178 kN).
        boom_cylinder: CylinderParams {
            count: 2,
            bore_m: 0.075,
            rod_m: 0.04,
            stroke_m: 0.59,
            port_relief_pa: 23e6,
            relief_flow_gain: 2e-12,
        },
        bucket_cylinder: CylinderParams {
            count: 1,
            bore_m: 0.08,
            rod_m: 0.045,
            stroke_m: 0.37,
            port_relief_pa: 23e6,
            relief_flow_gain: 2e-12,
        },
        // Paper: servo-driven valves, deadband up to about 0.5, poor repeatability.
        // Estimates: deadband 0.45 +- 0.015 from episode to episode (at +- 0.03 the
        // PI ALC's payload spreads as much as saturated digging's); 0.15 s servo lag;
        // the flow coefficient passes pump flow at 2 MPa; backlash 0.04 of the command
        // range, a few degrees of a hobby servo's gear play over its 90 deg of travel.
        boom_valve: ValveParams {
            deadband: 0.45,
            deadband_sd: 0.015,
            spool_time_constant_s: 0.15,
            flow_coefficient: 4.7e-7,
            servo_backlash: 0.04,
        },
        bucket_valve: ValveParams {
            deadband: 0.45,
            deadband_sd: 0.015,
            spool_time_constant_s: 0.15,
            flow_coefficient: 4.7e-7,
            servo_backlash: 0.04,
        },
        // Paper: fixed displacement, open centre. Estimates: 40 L/min at 2700 rpm,
        // 0.6 MPa neutral pressure drop, 21 MPa relief; the centre passage closed by
        // 10 % of the metering travel, so that a valve just past its deadband still
        // builds pressure under load (at 30 % the one-sided P ALC's small openings
        // could not move a loaded bucket at all, where the field's Case 1 curled on,
        // slowly, to breakout).
        supply: SupplyParams::OpenCentre {
            displacement_m3_per_rad: 2.36e-6,
            bypass_coefficient: 8.6e-7,
            bypass_closed_at: 0.1,
            relief_pa: 21e6,
        },
        tank_pressure_pa: 0.3e6,
        engine: EngineParams { idle_speed_rad_s: 1000.0 * RPM, max_speed_rad_s: 2700.0 * RPM },
        drivetrain: DrivetrainParams {
            // Estimate: hydrostatic drive, about 30 kN at stall (traction-limited on asphalt),
            // 10 and 20 km/h ranges.
            forward_gears: vec![
                GearParams { stall_force_n: 30e3, max_speed_mps: 2.8 },
                GearParams { stall_force_n: 15e3, max_speed_mps: 5.6 },
            ],
            reverse_gear: GearParams { stall_force_n: 30e3, max_speed_mps: 2.8 },
            // Estimate: full brake overcomes full tractive force.
            brake_force_max_n: 36e3,
            // Estimate: four 12.5-18 tyres, about 2.5e5 N/m each along the ground.
            tyre_stiffness_n_per_m: 1.0e6,
        },
        sensors: SensorParams {
            // Paper: extensions 10 Hz, pressures about 107 Hz.
            extension_rate_hz: 10.0,
            pressure_rate_hz: 107.0,
            // Estimate.
            speed_rate_hz: 10.0,
            // Estimate: string potentiometers and 40 MPa transducers (0.25 % FS).
            extension_noise_m: 0.001,
            angle_noise_rad: 0.002,
            pressure_noise_pa: 0.1e6,
            speed_noise_mps: 0.02,
            force_scale: 1.0,
            // Estimate: string potentiometers re-zeroed each field day drift by a few
            // millimetres; 3 mm of boom extension moves the lip about 1.4 cm.
            extension_bias_sd_m: 0.003,
            // Paper: pressures at about 107 Hz, sometimes 87 Hz. Estimate: 87 Hz in
            // three episodes of ten.
            pressure_rate_alt_hz: 87.0,
            pressure_rate_alt_probability: 0.3,
            extension_resolution_m: 0.0,
        },
        // Paper: Md = (Fh - 3.9e4) / 51.8 kg, in the weighing pose (pose: estimate).
        weighing: WeighingParams { offset: 3.9e4, slope_per_kg: 51.8, boom_extension_m: 0.313, bucket_extension_m: 0.26 },
    }
}

/// Atlas Copco ST14, the field study's 14-tonne underground LHD.
pub fn st14() -> MachineParams {
    MachineParams {
        name: "st14".into(),
        body: BodyParams {
            // Spec: about 40 t operating mass; less estimated boom and bucket.
            mass_kg: 30_800.0,
            // Estimate: about a third of the chassis weight on the front axle when empty.
            cg_x_m: -2.6,
            // Estimate: ST14-class wheelbase.
            wheelbase_m: 3.9,
            // Estimate.
            boom_mass_kg: 5000.0,
            // Estimate: 6.4 m3 heavy-duty bucket.
            bucket_mass_kg: 4200.0,
        },
        linkage: LinkageParams {
            // Estimate: ST14 is 2.55 m tall (spec); pivot below that.
            boom_pivot_m: [-1.2, 2.0],
            boom_length_m: 3.1,
            boom_triangle: TriangleParams {
                a_m: 1.6,
                b_m: 0.75,
                gamma_offset_rad: FRAC_PI_2,
                angle_at_retracted_rad: (-40f64).to_radians(),
            },
            bucket_triangle: TriangleParams { a_m: 1.3, b_m: 0.5, gamma_offset_rad: 50f64.to_radians(), angle_at_retracted_rad: 0.0 },
            // Estimate: puts a level bucket at about 0.12 m of bucket extension, so that the
            // paper's breakout extensions (0.50, 0.52 m) mean a fully curled bucket.
            bucket_pitch_offset_rad: 17f64.to_radians(),
            lip_m: [1.5, -0.42],
            heel_m: [-0.1, -0.40],
            bucket_cg_m: [0.6, -0.2],
            load_cg_m: [0.7, -0.05],
            boom_cg_fraction: 0.5,
        },
        bucket: BucketParams {
            // Paper: 14 t, 6.4 m3 heaped. Spec: 2.8 m machine width.
            width_m: 2.8,
            heaped_volume_m3: 6.4,
            level_fraction: 0.55,
            full_pitch_rad: 40f64.to_radians(),
            // Estimate: as for the R520S; with the drift piles' density this reaches
            // the paper's 13-15 t near-limit payloads.
            fill_factor_max: 1.15,
            opening_height_m: 1.3,
            // Estimate, as for the R520S.
            pressure_centre_fraction: 0.4,
            profile: None,
        },
        // Brief: two 220 mm bores at 25 MPa give about 1.9 MN. Rod: estimate.
        boom_cylinder: CylinderParams {
            count: 2,
            bore_m: 0.22,
            rod_m: 0.12,
            stroke_m: 0.94,
            port_relief_pa: 28e6,
            relief_flow_gain: 2e-11,
        },
        // Estimate: one 200 mm bucket cylinder: about 220 kN breakout at the lip (spec).
        bucket_cylinder: CylinderParams {
            count: 1,
            bore_m: 0.2,
            rod_m: 0.11,
            stroke_m: 0.56,
            port_relief_pa: 28e6,
            relief_flow_gain: 2e-11,
        },
        // Paper: proportional valves. Estimate: small deadband, 50 ms spool; bucket
        // coefficient gives the paper's vAmax = 0.08 m/s at full opening.
        boom_valve: ValveParams {
            deadband: 0.05,
            deadband_sd: 0.0,
            spool_time_constant_s: 0.05,
            flow_coefficient: 1.2e-6,
            servo_backlash: 0.0,
        },
        bucket_valve: ValveParams {
            deadband: 0.05,
            deadband_sd: 0.0,
            spool_time_constant_s: 0.05,
            flow_coefficient: 6.2e-7,
            servo_backlash: 0.0,
        },
        // Paper: closed centre, constant pressure. Estimate: 25 MPa, 350 L/min at 2100 rpm.
        supply: SupplyParams::ClosedCentre { pressure_pa: 25e6, max_displacement_m3_per_rad: 2.65e-5 },
        tank_pressure_pa: 0.3e6,
        // Paper: 1674 N m at 1350 rpm. Estimate: 800 rpm idle, 2100 rpm governed.
        engine: EngineParams { idle_speed_rad_s: 800.0 * RPM, max_speed_rad_s: 2100.0 * RPM },
        drivetrain: DrivetrainParams {
            // Estimate: four gears; first gear reaches the paper's entry speed (about
            // 5 km/h) against the pile; stall force near the traction limit.
            forward_gears: vec![
                GearParams { stall_force_n: 260e3, max_speed_mps: 1.6 },
                GearParams { stall_force_n: 150e3, max_speed_mps: 2.8 },
                GearParams { stall_force_n: 85e3, max_speed_mps: 4.7 },
                GearParams { stall_force_n: 50e3, max_speed_mps: 7.0 },
            ],
            reverse_gear: GearParams { stall_force_n: 260e3, max_speed_mps: 1.6 },
            brake_force_max_n: 400e3,
            // Estimate: four 26.5R25 tyres, about 1.5e6 N/m each along the ground.
            tyre_stiffness_n_per_m: 6.0e6,
        },
        sensors: SensorParams {
            // Estimate: the rig control system's bus rate.
            extension_rate_hz: 50.0,
            pressure_rate_hz: 50.0,
            speed_rate_hz: 50.0,
            extension_noise_m: 0.001,
            angle_noise_rad: 0.002,
            pressure_noise_pa: 0.15e6,
            speed_noise_mps: 0.02,
            // Brief: the reported boom force is a vehicle signal about 5-10x the physical
            // force. Estimate: 5x puts the dig's force levels at the paper's 9-11 MN.
            force_scale: 5.0,
            // Estimate: the rig's extension sensors, calibrated at installation.
            extension_bias_sd_m: 0.002,
            pressure_rate_alt_hz: 0.0,
            pressure_rate_alt_probability: 0.0,
            extension_resolution_m: 0.0,
        },
        // Found with `calibrate_weighing` (known masses 0 and 14 t) at the weighing
        // pose below (pose: estimate); a test checks them against the procedure.
        weighing: WeighingParams { offset: 1.610e6, slope_per_kg: 243.14, boom_extension_m: 0.5, bucket_extension_m: 0.45 },
    }
}
