//! One physics step, as a table of contents of named stages: pile engagement, loads
//! on the cylinders, the step's length (a free-air step where nothing touches the
//! bucket), valves, supply and cylinders, the pile's curl reaction, axle loads
//! and the drive, integration, the mobilised curl resistance, bucket contents, ground
//! truth, sensors, the health check. Each stage is a function below, in that order.
//! A step at rest (`rest`: the state as the step before left it, the command and the
//! valves' openings unchanged) advances only time, the valves and the sensors, and
//! checks the state's health.

use nalgebra::Vector2;

use crate::command::Command;
use crate::coupling::PileCoupling;
use crate::divergence::check_state;
use crate::drivetrain::{self, DriveStep, GroundForces};
use crate::hydraulic_cylinder::Solution;
use crate::hydraulic_valve::{advance_spool, opening, servo_output};
use crate::linkage::Pose;
use crate::loads::{Loads, cylinder_loads};
use crate::machine::MachineParams;
use crate::math;
use crate::pile::{Engagement, FloorParams, Pile, Sweep};
use crate::plant::Plant;
use crate::plant_params::PlantParams;
use crate::rest::Taken;
use crate::state::{Derived, State};
use crate::supply::{self, Actuator, Search};
use crate::truth::Truth;

/// Time constant of material spilling over the lip once the bucket holds more than
/// its capacity at the current pitch [s]. Estimate.
const SPILL_TIME_S: f64 = 0.4;

/// The hydraulic solution of one step.
struct Hydraulics {
    supply_pa: f64,
    boom: Solution,
    bucket: Solution,
}

impl Plant {
    /// Advances the plant under `cmd` by one physics step, or, when the bucket touches
    /// neither pile nor floor and `steps_left` allow, by one free-air step spanning
    /// `PlantParams::free_air_steps` of them; returns the physics steps it spanned.
    pub(crate) fn substep(&mut self, cmd: &Command, steps_left: u64) -> u64 {
        if let Some(span) = self.rest_step(cmd, steps_left) {
            return span;
        }
        let params = &*self.params;
        let (m, d) = (&params.machine, &self.derived);
        let s = &mut self.state;

        // Pile engagement at the lip (pile frame: from the toe along the ground, height
        // above the floor under it); the mobilised curl resistance cannot exceed what
        // the material can give here.
        let pose = s.pose;
        // The wheels' line, once per step (it moves by millimetres in one).
        let frame = s.frame(m);
        let contact = s.floor_contact(m, d, &pose, &frame);
        let lip_pile = s.to_pile(pose.lip, contact.lip_floor_m);
        let eng = self.pile.engagement(lip_pile, m.bucket.width_m);
        let mut coupling = PileCoupling::of(&eng);
        // The thrust confines the material: the curl resistance grows with the pile's
        // reaction to penetration (last step's).
        if coupling.curl_limit > 0.0 {
            coupling.curl_limit += params.pile.curl_confinement * s.pile_force;
        }
        s.curl_mobilised = s.curl_mobilised.clamp(-coupling.curl_limit, coupling.curl_limit);
        let floor = self.pile.floor().clone();
        // Loads on the cylinders from weights, pile and floor (statics).
        let carried = if self.pile.simulates_contents() { 0.0 } else { s.mass - self.pile.simulated_contents_kg() };
        let loads = cylinder_loads(m, &pose, &s.load_state(), carried, &eng, &coupling, &floor, &contact, d.lip_radius);
        // Nothing touches the bucket: the step may span several.
        let span = free_air_span(params, steps_left, !eng.in_pile && loads.floor_force == 0.0 && !self.pile.has_bodies());
        let (dt, spool_fraction) = step_length(params, d, span);
        let openings = valves(spool_fraction, s, cmd);
        let engine_speed = m.engine.speed(cmd.throttle);
        let search = Search { method: params.pressure_solve, guess_pa: s.truth.supply_pa };
        let hyd = hydraulics(m, s, search, engine_speed, openings, &loads);
        let curl_lip = curl_reaction(s, &eng, &coupling, &loads, &hyd.bucket);
        let stiffness = contact_stiffness(params, &eng, &coupling, d);
        let drive = drive(m, s, cmd, engine_speed, &eng, &coupling, &floor, &loads, stiffness, dt);
        let next = integrate(m, d, s, &drive, &hyd, dt);
        mobilise_curl(d, s, &pose, &next, coupling.curl_limit);
        let lip_next = s.point_to_pile(next.lip, &frame);
        let capacity = fill(&mut self.pile, m, d, s, lip_pile, lip_next, &pose, &next, dt);
        s.pose = next;
        s.time += dt;
        s.boom_sol = hyd.boom;
        s.bucket_sol = hyd.bucket;
        let work = s.truth.actuator_work_j + actuator_power(&hyd) * dt;
        let bucket = Contents { settled: self.pile.settled(), capacity_m3: capacity, actuator_work_j: work };
        s.truth = truth(s, lip_next, &next, &hyd, &eng, &loads, &drive, curl_lip, &bucket);
        s.sample_sensors(m, engine_speed, cmd);
        s.ended = check_state(s);
        let moving = eng.in_pile
            || self.pile.has_bodies()
            || hyd.boom.velocity != 0.0
            || hyd.bucket.velocity != 0.0
            || s.speed != 0.0
            || s.ended.is_some();
        let free_air = loads.floor_force == 0.0;
        s.resting = s.resting.after(Taken { cmd, span, openings, free_air, moving }, || s.rest_inputs());
        s.whole_steps += 1;
        span
    }

    /// One physics step at rest (`rest`), if the state rests under `cmd` and the
    /// valves' openings stay as they were; returns the steps it spanned. Otherwise
    /// `None`, the state untouched, for a step taken whole.
    #[inline]
    fn rest_step(&mut self, cmd: &Command, steps_left: u64) -> Option<u64> {
        if !self.rest {
            return None;
        }
        let (params, d) = (&*self.params, &self.derived);
        let (rest, span) = self.state.resting.for_step(|free_air| free_air_span(params, steps_left, free_air))?;
        if !rest.under(cmd) {
            return None;
        }
        let s = &mut self.state;
        let (dt, fraction) = step_length(params, d, span);
        // The valves as a step taken whole advances them, kept only if the openings hold.
        let valves = ValveStep::of(fraction, s, cmd);
        if !rest.holds(valves.openings) {
            return None;
        }
        valves.apply(s);
        s.time += dt;
        s.sample_sensors(&params.machine, params.machine.engine.speed(cmd.throttle), cmd);
        // The health check after every physics step, this one too.
        s.ended = check_state(s);
        s.rest_steps += span;
        Some(span)
    }
}

/// Physics steps the next step spans: `free_air_steps` when nothing touches the
/// bucket (`free_air`) and they fit in the call's `steps_left`, else one.
#[inline]
fn free_air_span(params: &PlantParams, steps_left: u64, free_air: bool) -> u64 {
    let k = params.free_air_steps as u64;
    if k > 1 && steps_left >= k && free_air { k } else { 1 }
}

/// The length of a step spanning `span` physics steps [s], and the spools' lag over it.
#[inline]
fn step_length<'a>(params: &PlantParams, d: &'a Derived, span: u64) -> (f64, &'a [f64; 2]) {
    if span > 1 { (params.dt_s * span as f64, &d.free_air_spool_fraction) } else { (params.dt_s, &d.spool_fraction) }
}

/// One step of the valves: the servos follow their commands through their backlash,
/// the spools lag the servos; the deadband gives the metering openings.
pub(crate) struct ValveStep {
    servo: [f64; 2],
    spools: [f64; 2],
    pub openings: [f64; 2],
}

impl ValveStep {
    /// The valves one step on from `s` under `cmd`.
    #[inline]
    pub fn of(spool_fraction: &[f64; 2], s: &State, cmd: &Command) -> Self {
        let servo = [servo_output(s.backlash[0], s.servo[0], cmd.boom), servo_output(s.backlash[1], s.servo[1], cmd.bucket)];
        let spools = [advance_spool(spool_fraction[0], s.boom_spool, servo[0]), advance_spool(spool_fraction[1], s.bucket_spool, servo[1])];
        let openings = [opening(spools[0], s.boom_deadband), opening(spools[1], s.bucket_deadband)];
        ValveStep { servo, spools, openings }
    }

    /// Moves the state's servos and spools there.
    #[inline]
    pub fn apply(&self, s: &mut State) {
        s.servo = self.servo;
        [s.boom_spool, s.bucket_spool] = self.spools;
    }
}

/// Valves: one step of them, applied; the metering openings.
#[inline]
fn valves(spool_fraction: &[f64; 2], s: &mut State, cmd: &Command) -> [f64; 2] {
    let v = ValveStep::of(spool_fraction, s, cmd);
    v.apply(s);
    v.openings
}

/// Supply and cylinders, solved together.
#[inline]
fn hydraulics(m: &MachineParams, s: &State, search: Search, engine_speed: f64, openings: [f64; 2], loads: &Loads) -> Hydraulics {
    let acts = [
        Actuator {
            cylinder: &m.boom_cylinder,
            opening: openings[0],
            flow_coefficient: m.boom_valve.flow_coefficient,
            load: loads.boom,
            extension: s.boom_ext,
        },
        Actuator {
            cylinder: &m.bucket_cylinder,
            opening: openings[1],
            flow_coefficient: m.bucket_valve.flow_coefficient,
            load: loads.bucket,
            extension: s.bucket_ext,
        },
    ];
    let (supply_pa, [boom, bucket]) = supply::solve(&m.supply, search, engine_speed, m.tank_pressure_pa, &acts);
    Hydraulics { supply_pa, boom, bucket }
}

/// The pile's share of the bucket cylinder's force is its resistance to curl; by the
/// laws it also pushes on the lip (and through it on the boom) next step. Returns the
/// curl resistance at the lip [N].
#[inline]
fn curl_reaction(s: &mut State, eng: &Engagement, coupling: &PileCoupling, loads: &Loads, bucket: &Solution) -> f64 {
    let curl_cyl = if eng.in_pile { bucket.force - loads.bucket_without_pile } else { 0.0 };
    let curl_lip = curl_cyl / loads.lip_lever;
    s.curl_force = if coupling.laws { -curl_lip * loads.curl_tangent } else { Vector2::zeros() };
    curl_lip
}

/// Stiffness of the elastic contact between the machine and the pile it pushes: the
/// muck in front of the bucket (modulus times the engaged face, over the bucket's
/// floor length) in series with the tyres. Zero (a rigid contact) out of the pile
/// and for a measured reaction.
#[inline]
fn contact_stiffness(p: &PlantParams, eng: &Engagement, coupling: &PileCoupling, d: &Derived) -> f64 {
    if !(coupling.laws && eng.in_pile) {
        return 0.0;
    }
    let b = &p.machine.bucket;
    let engaged = eng.depth_m.clamp(0.1 * b.opening_height_m, b.opening_height_m);
    let pile = p.pile.elastic_modulus_pa * b.width_m * engaged / d.floor_length;
    let tyres = p.machine.drivetrain.tyre_stiffness_n_per_m;
    pile * tyres / (pile + tyres)
}

/// Axle loads and the drive along the ground: tractive force after the brake, up to
/// what the tyres transmit, against rolling, floor friction and the pile.
#[allow(clippy::too_many_arguments)]
#[inline]
fn drive(
    m: &MachineParams,
    s: &mut State,
    cmd: &Command,
    engine_speed: f64,
    eng: &Engagement,
    coupling: &PileCoupling,
    floor: &FloorParams,
    loads: &Loads,
    pile_stiffness: f64,
    dt: f64,
) -> DriveStep {
    let ratio = engine_speed / m.engine.max_speed_rad_s;
    let engine_force = m.drivetrain.engine_force(cmd.gear, ratio, s.wheel_speed);
    let brake = cmd.brake * m.drivetrain.brake_force_max_n;
    let ground = GroundForces {
        wheel_force: drivetrain::wheel_force(engine_force, brake),
        brake_capacity: brake,
        traction_peak: floor.tyre_friction_peak * (loads.front_axle + loads.rear_axle),
        traction_slide: floor.tyre_friction_slide * (loads.front_axle + loads.rear_axle),
        rolling: floor.rolling_resistance * (loads.front_axle + loads.rear_axle),
        pile_static: coupling.pile_static,
        pile_damping: coupling.pile_damping,
        floor_friction: floor.steel_friction * loads.floor_force,
        mass: m.total_mass() + s.mass,
        pile_stiffness,
    };
    let drive = drivetrain::advance(&ground, s.speed, s.compression, dt);
    s.compression = drive.compression_m;
    s.pile_force = if eng.in_pile { drive.pile_force } else { 0.0 };
    s.wheel_speed = if drive.slipping { m.drivetrain.converter_speed(cmd.gear, ratio, drive.traction_force) } else { drive.speed };
    s.floor_limit = loads.floor_limit;
    drive
}

/// Integrate (semi-implicit: positions move with the new velocities); returns the new pose.
#[inline]
fn integrate(m: &MachineParams, d: &Derived, s: &mut State, drive: &DriveStep, hyd: &Hydraulics, dt: f64) -> Pose {
    s.speed = drive.speed;
    s.x += s.speed * dt;
    s.boom_ext = (s.boom_ext + hyd.boom.velocity * dt).clamp(0.0, m.boom_cylinder.stroke_m);
    s.bucket_ext = (s.bucket_ext + hyd.bucket.velocity * dt).clamp(0.0, m.bucket_cylinder.stroke_m);
    m.linkage.pose_with(&d.linkage, s.boom_ext, s.bucket_ext)
}

/// Dahl model: the resistance follows the lip's travel along its curl arc,
/// approaching the limit over `curl_mobilisation_m` of travel, so a reversal
/// unloads the material gradually instead of flipping the force at once.
#[inline]
fn mobilise_curl(d: &Derived, s: &mut State, pose: &Pose, next: &Pose, limit: f64) {
    let arc = (next.curl_angle - pose.curl_angle) * d.lip_radius;
    if arc != 0.0 && limit > 0.0 {
        let target = limit * arc.signum();
        s.curl_mobilised = target + (s.curl_mobilised - target) * math::exp(-arc.abs() / d.curl_mobilisation);
    }
}

/// Bucket contents: capture from the pile, spill over capacity; returns the capacity
/// at the new pitch [m^3].
#[allow(clippy::too_many_arguments)]
fn fill<P: Pile>(
    pile: &mut P,
    m: &MachineParams,
    d: &Derived,
    s: &mut State,
    lip_from: Vector2<f64>,
    lip_to: Vector2<f64>,
    pose: &Pose,
    next: &Pose,
    dt: f64,
) -> f64 {
    let capacity = d.capacity(&m.bucket, next.bucket_pitch);
    let room = capacity - s.volume;
    let sweep = Sweep {
        lip_from,
        lip_to,
        floor_dir: next.floor_dir,
        floor_dir_from: pose.floor_dir,
        curl_arc_m: (next.curl_angle - pose.curl_angle).max(0.0) * d.lip_radius,
        width_m: m.bucket.width_m,
        opening_height_m: m.bucket.opening_height_m,
        room_m3: room,
        dt_s: dt,
    };
    let got = pile.capture(&sweep);
    s.volume += got.volume_m3;
    s.mass += got.mass_kg;
    // Only what the plant carries spills this way; simulated fragments fall out.
    if s.volume > capacity && !pile.simulates_contents() {
        let spill = (s.volume - capacity) * (dt / SPILL_TIME_S).min(1.0);
        s.mass -= spill * (s.mass - pile.simulated_contents_kg()) / s.volume;
        s.volume -= spill;
    }
    capacity
}

/// The actuators' power in the study's Wd sense: force times the rod's speed,
/// summed over boom and bucket [W].
#[inline]
fn actuator_power(hyd: &Hydraulics) -> f64 {
    hyd.boom.force * hyd.boom.velocity.abs() + hyd.bucket.force * hyd.bucket.velocity.abs()
}

/// What the step's truth takes beside the state: the pile's settled state, what the
/// bucket holds at its new pitch [m^3] and the actuator work so far [J].
struct Contents {
    settled: bool,
    capacity_m3: f64,
    actuator_work_j: f64,
}

/// Ground truth after the step.
#[allow(clippy::too_many_arguments)]
#[inline]
fn truth(
    s: &State,
    lip: Vector2<f64>,
    next: &Pose,
    hyd: &Hydraulics,
    eng: &Engagement,
    loads: &Loads,
    drive: &DriveStep,
    curl_lip: f64,
    c: &Contents,
) -> Truth {
    Truth {
        machine_x_m: s.x,
        machine_speed_mps: s.speed,
        lip_x_m: lip.x,
        lip_z_m: lip.y,
        bucket_pitch_rad: next.bucket_pitch,
        boom_angle_rad: next.boom_angle,
        boom_extension_m: s.boom_ext,
        bucket_extension_m: s.bucket_ext,
        boom_velocity_mps: hyd.boom.velocity,
        bucket_velocity_mps: hyd.bucket.velocity,
        boom_force_n: hyd.boom.force,
        bucket_force_n: hyd.bucket.force,
        supply_pa: hyd.supply_pa,
        payload_kg: s.mass,
        payload_m3: s.volume,
        pile_force_n: s.pile_force,
        curl_force_n: curl_lip,
        floor_force_n: loads.floor_force,
        spill_force_n: loads.spill_force,
        front_axle_n: loads.front_axle,
        rear_axle_n: loads.rear_axle,
        front_lifted: loads.front_lifted,
        traction_n: drive.traction_force,
        wheel_slip: drive.slipping,
        boom_relieving: hyd.boom.relieving,
        boom_stalled: hyd.boom.stalled,
        bucket_stalled: hyd.bucket.stalled,
        depth_m: eng.depth_m,
        penetration_m: eng.penetration_m,
        in_pile: eng.in_pile,
        oversize_contact: eng.oversize,
        settled: c.settled,
        boom_deadband: s.boom_deadband,
        bucket_deadband: s.bucket_deadband,
        actuator_work_j: c.actuator_work_j,
        capacity_m3: c.capacity_m3,
    }
}
