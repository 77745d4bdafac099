//! Policy presets for the presets' machines: the field study's gains where it gives
//! them, estimates (with the reason) where it does not.

use loader_gym_plant::{MachineParams, SupplyParams};

use crate::admittance::AdmittanceLaw;
use crate::alc_params::{AlcParams, Pose, StuckParams};
use crate::dig_law::DigLaw;
use crate::expert::ExpertParams;
use crate::operator::OperatorParams;
use crate::pose_control::PoseControl;
use crate::valve_map::ValveMap;

/// Lip height of the taught entry pose above the floor [m]. Paper: "bucket flat,
/// scraping the floor". Estimate: 2 cm, as low as a technician teaches it without
/// dragging the lip with a perfect pose; the pose actually reached varies by the
/// extension sensors' offsets and the pose tolerance (1 mm of boom extension moves
/// the lip about 4-5 mm), and the floor under the lip by its roughness and spill.
pub const ENTRY_LIP_M: f64 = 0.02;

/// Names of the built-in policies.
pub const POLICY_PRESETS: [&str; 6] = ["case1", "case2", "case3", "saturated", "operator", "expert"];

/// The built-in policies that exist for a machine: the paper ran Cases 1 and 2 on
/// the R520S (gains in N) and Case 3 on the ST14 (gains in its vehicle units); the
/// baselines run on both.
pub fn policies_for(machine: &MachineParams) -> &'static [&'static str] {
    if is_surface(machine) { &["case1", "case2", "saturated", "operator", "expert"] } else { &["case3", "saturated", "operator", "expert"] }
}

/// The one place the presets tell the study's two machine families apart, by their
/// hydraulics: the R520S's fixed pump and open-centre valves (servo-driven, deadband
/// near 0.5, gains in N) against the ST14's closed-centre constant-pressure supply
/// (proportional valves, gains in its vehicle units). A machine edited from a preset
/// keeps its family's controller presets.
fn is_surface(machine: &MachineParams) -> bool {
    matches!(machine.supply, SupplyParams::OpenCentre { .. })
}

/// Extensions that put a level bucket's lip `lip_height_m` above the floor: the
/// entry pose a technician teaches the machine.
pub fn entry_pose(machine: &MachineParams, lip_height_m: f64) -> Pose {
    let (boom, bucket) = machine.linkage.level_bucket_extensions(lip_height_m);
    Pose {
        boom_extension_m: boom.clamp(0.0, machine.boom_cylinder.stroke_m),
        bucket_extension_m: bucket.clamp(0.0, machine.bucket_cylinder.stroke_m),
    }
}

/// The velocity-to-valve map of a machine. Estimates: deadband compensation at the
/// valve's nominal deadband plus 0.05 (R520S: the paper's 0.5); full scale fitted to
/// the paper's saturation findings (R520S Case 1 gain sweep: saturated at kp 1e-5,
/// mostly at 5e-6, the range between deadband and full at 1e-6; ST14 kA doubling)
/// and, on the R520S, to the PI ALC's dig time (0.1 m/s: 5.4 s; 0.05 m/s: 3.6 s,
/// against the field's 9.6 s).
pub fn valve_map(machine: &MachineParams) -> ValveMap {
    let r520s_like = is_surface(machine);
    ValveMap {
        deadband_compensation: (machine.bucket_valve.deadband + 0.05).min(0.95),
        full_scale_velocity_mps: if r520s_like { 0.1 } else { 0.004 },
    }
}

fn base(machine: &MachineParams, law: DigLaw) -> AlcParams {
    let surface = is_surface(machine);
    let stroke = machine.bucket_cylinder.stroke_m;
    AlcParams {
        law,
        // Paper: dt = 0.099 s on the R520S. Estimate: 20 Hz on the ST14's rig.
        control_period_s: if surface { 0.099 } else { 0.05 },
        // Paper: bucket flat, scraping the floor (see ENTRY_LIP_M).
        entry_pose: entry_pose(machine, ENTRY_LIP_M),
        weigh_pose: Pose { boom_extension_m: machine.weighing.boom_extension_m, bucket_extension_m: machine.weighing.bucket_extension_m },
        // Estimate: slow enough near the pose that the spool lag does not overshoot.
        pose_control: PoseControl {
            gain_per_m: 4.0,
            deadband_compensation: (machine.boom_valve.deadband + 0.1).min(0.95),
            tolerance_m: 0.003,
        },
        // Estimate: twice the slowest approach measured. A loaded ST14 raising its boom
        // from the dig to the weighing pose takes 14.8-15.0 s (the proportional
        // approach crawls over its last centimetres). At 15 s (an earlier default) that
        // approach timed out in 3 of 100 study digs on the reduced pile and in 6 of 20
        // on the multiscale pile, a failure the field never reported (its failed digs
        // failed at entry).
        pose_timeout_s: 30.0,
        // Estimates: about twice the empty bucket's holding force at the entry pose.
        entry_force: if surface { 55e3 } else { 4.0e6 },
        approach_timeout_s: 20.0,
        throttle: 1.0,
        // Paper: R520S full throttle with about 50 % brake; ST14 full throttle, no brake.
        brake: if surface { 0.5 } else { 0.0 },
        gear: 1,
        // Paper: ST14 0.500 m (later 0.520 m). Estimate: R520S at 92 % of its stroke.
        breakout_extension_m: if surface { 0.92 * stroke } else { 0.520 },
        // Estimates: a dig over 40 s (R520S) or 20 s (ST14, about twice its tuned
        // ALC's dig time) has failed in practice.
        dig_timeout_s: if surface { 40.0 } else { 20.0 },
        // Paper: neutral, wait, forward, count; more than 5 loops. Estimates: rates and times.
        stuck: StuckParams {
            rate_tolerance_mps: 0.004,
            window_s: 1.0,
            neutral_wait_s: 1.0,
            max_loops: 5,
            stall_time_s: 8.0,
            neutral_brake: 0.0,
        },
        settle_s: 2.0,
        weigh_s: 1.0,
    }
}

/// A policy preset for a machine, one of `policies_for(machine)`: `case1`, `case2`
/// (R520S), `case3` (ST14), `saturated`, `operator`, `expert`.
pub fn alc_preset(machine: &MachineParams, name: &str) -> Option<AlcParams> {
    if !policies_for(machine).contains(&name) {
        return None;
    }
    let valve = valve_map(machine);
    let law = match name {
        // Paper: fT = 80 kN (tuned from 88 kN), kp = 1.1e-7 (tuned from 1e-5, 5e-6).
        "case1" => DigLaw::Admittance { law: AdmittanceLaw::OneSidedP { target: 80e3, kp: 1.1e-7 }, valve },
        // Paper: kp = 1.0e-7, ki = 1.2e-7, fT = 178 kN, dt = 0.099 s, Efmax = 1.25e4 dt.
        "case2" => {
            DigLaw::Admittance { law: AdmittanceLaw::Pi { target: 178e3, kp: 1.0e-7, ki: 1.2e-7, integral_max: 1.25e4 * 0.099 }, valve }
        }
        // Paper: kA = 0.001 (m/s)/MN, fT = 10 MN (vehicle units: 10e6 and 1e-9).
        "case3" => DigLaw::Admittance { law: AdmittanceLaw::TwoSidedP { target: 10e6, kp: 1e-9 }, valve },
        "saturated" => DigLaw::Saturated,
        // Estimates (see `operator`): one pump per 1.5 s, open 40 % of it, the first
        // 0.5 s after entry; 30 % from dig to dig, 15 % from cycle to cycle;
        // breakout judged by eye 4 cm before the ALC's, give or take 6 cm.
        "operator" => DigLaw::Operator(OperatorParams {
            period_s: 1.5,
            open_fraction: 0.4,
            open_command: 1.0,
            reaction_s: 0.5,
            run_variation: 0.3,
            cycle_jitter: 0.15,
            breakout_offset_m: -0.04,
            breakout_sd_m: 0.06,
        }),
        // Estimates (see `expert`): the operator's rhythm and timing as above; the
        // duty 40 % at the boom force of a dig going well (the R520S's field peak of
        // about 100 kN at 50 % brake; the ST14's median peak of 8.6 MN at its force
        // scale), 10 % with none felt; a 0.5 s lift at 60 % boom valve after 1 s
        // stopped; a full bucket judged to about a tenth of the last curl.
        "expert" => DigLaw::Expert(ExpertParams {
            period_s: 1.5,
            open_fraction: 0.4,
            min_open_fraction: 0.1,
            open_command: 1.0,
            feel_force: if is_surface(machine) { 100e3 } else { 8.5e6 },
            feel_lag_s: 0.3,
            reaction_s: 0.5,
            run_variation: 0.3,
            cycle_jitter: 0.15,
            stop_speed_mps: 0.05,
            stop_time_s: 1.0,
            lift_command: 0.6,
            lift_s: 0.5,
            breakout_sd_m: if is_surface(machine) { 0.02 } else { 0.04 },
        }),
        _ => return None,
    };
    let mut p = base(machine, law);
    if name == "operator" || name == "expert" {
        // A person keeps digging past the ALC's give-up time. Estimate.
        p.dig_timeout_s = 60.0;
    }
    if name == "expert" {
        // A person does not shift to neutral and back: they lift (the law's own).
        p.stuck.max_loops = 0;
    }
    Some(p)
}
