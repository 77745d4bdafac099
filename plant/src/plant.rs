//! The plant: a machine and a pile, stepped with commands, read through sensors.
//!
//! One physics step reads like a table of contents: valves, pile engagement, loads
//! on the cylinders, supply and cylinders, axle loads and drive, integration, bucket
//! contents, sensors, checks. Parameters are shared (`Arc`) and never change; reset
//! rebuilds the state from them and a seed, so it is cheap and deterministic.

use std::sync::Arc;

use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

use crate::check;
use crate::command::Command;
use crate::drivetrain::{self, GroundForces};
use crate::error::{EndReason, ParamError, StepError};
use crate::hydraulic_cylinder::{Load, Solution};
use crate::hydraulic_valve::{advance_spool, opening};
use crate::linkage::{LinkageCache, Pose, torque};
use crate::machine::MachineParams;
use crate::pile::rocks::BucketShape;
use crate::pile::{AnyPile, Engagement, Pile, PileModel, PileParams, PileVariation, ReducedPile, RockParams, RockPile, Sweep};
use crate::rng::Rng;
use crate::sensors::{Readings, SampleClock};
use crate::supply::{self, Actuator};
use crate::truth::Truth;

const G: f64 = 9.81;
/// Time constant of material spilling over the lip once the bucket holds more than
/// its capacity at the current pitch [s]. Estimate.
const SPILL_TIME_S: f64 = 0.4;

/// Where an episode starts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialParams {
    /// Horizontal distance from the lip to the pile's toe [m].
    pub lip_to_toe_m: f64,
    /// Boom cylinder extension [m].
    pub boom_extension_m: f64,
    /// Bucket cylinder extension [m].
    pub bucket_extension_m: f64,
}

/// Everything fixed about a plant: machine, pile, start, time step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantParams {
    /// The machine.
    pub machine: MachineParams,
    /// The pile.
    pub pile: PileParams,
    /// The start of each episode.
    pub initial: InitialParams,
    /// Physics time step [s].
    pub dt_s: f64,
    /// Which pile model the plant digs (default: the reduced pile).
    #[serde(default)]
    pub pile_model: PileModel,
    /// How the rigid-fragment pile is built and stepped (used when `pile_model` is rocks);
    /// `PlantParams::new` takes `RockParams::for_bucket` of the machine.
    #[serde(default)]
    pub rocks: RockParams,
}

impl PlantParams {
    /// A machine and a pile with a default start 2 m from the toe, boom and bucket
    /// at a quarter and a half of their strokes, and the default step for the machine.
    pub fn new(machine: MachineParams, pile: PileParams) -> Self {
        let dt_s = default_dt(&machine);
        let initial = InitialParams {
            lip_to_toe_m: 2.0,
            boom_extension_m: 0.25 * machine.boom_cylinder.stroke_m,
            bucket_extension_m: 0.5 * machine.bucket_cylinder.stroke_m,
        };
        let rocks = RockParams::for_bucket(&machine.bucket);
        PlantParams { machine, pile, initial, dt_s, pile_model: PileModel::Reduced, rocks }
    }

    /// The bucket as the rock world sees it: plates from the lip to the heel, the
    /// opening's height, the bucket's mass and the pile's rock-on-steel friction.
    pub fn rock_bucket(&self) -> BucketShape {
        let l = &self.machine.linkage;
        let floor = ((l.lip_m[0] - l.heel_m[0]).powi(2) + (l.lip_m[1] - l.heel_m[1]).powi(2)).sqrt();
        BucketShape {
            floor_length_m: floor,
            width_m: self.machine.bucket.width_m,
            height_m: self.machine.bucket.opening_height_m,
            plate_m: self.rocks.plate_thickness_m,
            mass_kg: self.machine.body.bucket_mass_kg,
            friction: self.pile.tool_friction,
        }
    }

    /// Checks every parameter, naming the field that is out of range.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.machine.validate("machine")?;
        self.pile.validate("pile")?;
        check::range("initial.lip_to_toe_m", self.initial.lip_to_toe_m, 0.0, 50.0)?;
        check::range("initial.boom_extension_m", self.initial.boom_extension_m, 0.0, self.machine.boom_cylinder.stroke_m)?;
        check::range("initial.bucket_extension_m", self.initial.bucket_extension_m, 0.0, self.machine.bucket_cylinder.stroke_m)?;
        check::range("dt_s", self.dt_s, 1e-4, 0.01)?;
        self.rocks.validate("rocks")
    }
}

/// Constants derived once from the parameters for the stepping hot path.
#[derive(Debug, Clone, Copy)]
struct Derived {
    /// Linkage constants.
    linkage: LinkageCache,
    /// Boom and bucket spool lag per step [-].
    spool_fraction: [f64; 2],
    /// Bucket pivot to lip [m].
    lip_radius: f64,
    /// Lip travel over which the curl resistance mobilises [m].
    curl_mobilisation: f64,
}

impl Derived {
    fn new(p: &PlantParams) -> Self {
        let m = &p.machine;
        Derived {
            linkage: m.linkage.cache(),
            lip_radius: m.linkage.lip_radius(),
            curl_mobilisation: p.pile.curl_mobilisation_m,
            spool_fraction: [m.boom_valve.spool_step_fraction(p.dt_s), m.bucket_valve.spool_step_fraction(p.dt_s)],
        }
    }
}

/// Default physics step: a quarter of the fastest sensor's period, rounded down to
/// whole milliseconds, within [1, 5] ms (R520S, 107 Hz pressures: 2 ms; ST14, 50 Hz:
/// 5 ms). The quasi-static model is stable at any of these; the ST14's and R520S's
/// dig metrics change by under 1 % (td, Md) between 1 ms and 5 ms
/// (`controllers/examples/dt_check.rs`).
pub fn default_dt(machine: &MachineParams) -> f64 {
    let s = &machine.sensors;
    let fastest = s.extension_rate_hz.max(s.pressure_rate_hz).max(s.speed_rate_hz);
    ((250.0 / fastest).floor() / 1000.0).clamp(0.001, 0.005)
}

/// Everything that evolves.
#[derive(Debug, Clone)]
struct State {
    time: f64,
    /// Requested time not yet simulated, carried between calls to `step` [s].
    time_debt: f64,
    x: f64,
    speed: f64,
    wheel_speed: f64,
    boom_ext: f64,
    bucket_ext: f64,
    boom_spool: f64,
    bucket_spool: f64,
    boom_deadband: f64,
    bucket_deadband: f64,
    volume: f64,
    mass: f64,
    pose: Pose,
    pile_force: f64,
    curl_force: Vector2<f64>,
    /// Mobilised resistance of the material to curl at the lip [N]; positive resists
    /// curling back. Follows the lip's motion (Dahl model) up to the pile's limit.
    curl_mobilised: f64,
    floor_limit: f64,
    boom_sol: Solution,
    bucket_sol: Solution,
    noise: Rng,
    clock: SampleClock,
    readings: Readings,
    truth: Truth,
    ended: Option<EndReason>,
}

/// A loader and a pile. Generic over the pile model; `AnyPile` (the model named by
/// `PlantParams::pile_model`) is the default.
#[derive(Debug, Clone)]
pub struct Plant<P: Pile = AnyPile> {
    params: Arc<PlantParams>,
    derived: Derived,
    pile: P,
    state: State,
}

impl Plant<AnyPile> {
    /// A plant with the pile model its parameters name, validated, reset to `seed`.
    /// The first rock-pile plant of a process pours its piles (seconds); later ones
    /// clone the shared snapshots.
    pub fn new(params: PlantParams, seed: u64) -> Result<Self, ParamError> {
        Self::from_shared(Arc::new(params), seed)
    }

    /// Like `new`, sharing parameters already validated elsewhere or not yet.
    pub fn from_shared(params: Arc<PlantParams>, seed: u64) -> Result<Self, ParamError> {
        params.validate()?;
        let pile_params = Arc::new(params.pile.clone());
        let pile = match params.pile_model {
            PileModel::Reduced => AnyPile::Reduced(ReducedPile::new(pile_params, seed, params.machine.bucket.heaped_volume_m3)),
            PileModel::Rocks => AnyPile::Rocks(Box::new(RockPile::new(
                pile_params,
                Arc::new(params.rocks.clone()),
                params.rock_bucket(),
                params.dt_s,
                seed,
            ))),
        };
        Ok(Self::with_pile(params, pile, seed))
    }
}

impl<P: Pile> Plant<P> {
    /// A plant with a given pile model; `params` must be valid.
    pub fn with_pile(params: Arc<PlantParams>, mut pile: P, seed: u64) -> Self {
        pile.reset(seed, params.machine.bucket.heaped_volume_m3, &PileVariation::default());
        let state = initial_state(&params, &params.initial, &pile, seed);
        Plant { derived: Derived::new(&params), params, pile, state }
    }

    /// Starts a new episode from `seed`: new pile, new noise, machine at the start.
    pub fn reset(&mut self, seed: u64) {
        let initial = self.params.initial.clone();
        self.reset_with(seed, &initial);
    }

    /// Like `reset`, from another start (domain randomisation of the start);
    /// extensions are held to the strokes and the distance to [0, 50] m.
    pub fn reset_with(&mut self, seed: u64, initial: &InitialParams) {
        self.reset_varied(seed, initial, &PileVariation::default());
    }

    /// Like `reset_with`, with the pile's parameters scaled for this episode.
    pub fn reset_varied(&mut self, seed: u64, initial: &InitialParams, variation: &PileVariation) {
        self.pile.reset(seed, self.params.machine.bucket.heaped_volume_m3, variation);
        self.state = initial_state(&self.params, initial, &self.pile, seed);
    }

    /// The parameters.
    pub fn params(&self) -> &PlantParams {
        &self.params
    }

    /// The parameters, shared.
    pub fn shared_params(&self) -> &Arc<PlantParams> {
        &self.params
    }

    /// What the sensors read now.
    pub fn readings(&self) -> &Readings {
        &self.state.readings
    }

    /// Ground truth now.
    pub fn truth(&self) -> &Truth {
        &self.state.truth
    }

    /// The pile.
    pub fn pile(&self) -> &P {
        &self.pile
    }

    /// The pile, mutably (to advance or inspect a simulated pile between steps).
    pub fn pile_mut(&mut self) -> &mut P {
        &mut self.pile
    }

    /// Why the episode ended, if it has.
    pub fn ended(&self) -> Option<EndReason> {
        self.state.ended
    }

    /// Simulated time since reset [s].
    pub fn time(&self) -> f64 {
        self.state.time
    }

    /// Holds `command` for `duration_s` and returns the sensor readings at the end.
    /// Time advances in whole physics steps; the part of `duration_s` that does not
    /// fill a step is carried to the next call, so a 0.099 s control period on a 2 ms
    /// step averages 0.099 s. An invalid command or duration is refused with the state
    /// unchanged; a diverging state ends the episode.
    pub fn step(&mut self, command: &Command, duration_s: f64) -> Result<&Readings, StepError> {
        if let Some(reason) = self.state.ended {
            return Err(StepError::Ended(reason));
        }
        command.validate(self.params.machine.drivetrain.forward_gears.len())?;
        if !(duration_s.is_finite() && duration_s > 0.0 && duration_s <= 60.0) {
            return Err(StepError::Command(crate::error::CommandError {
                field: "duration_s",
                value: format!("{duration_s}"),
                allowed: "a finite number in (0, 60]".into(),
            }));
        }
        let wanted = duration_s + self.state.time_debt;
        let n = (wanted / self.params.dt_s).round().max(0.0) as u64;
        self.state.time_debt = wanted - n as f64 * self.params.dt_s;
        for _ in 0..n {
            self.substep(command);
            if self.state.ended.is_some() {
                break;
            }
        }
        Ok(&self.state.readings)
    }

    fn substep(&mut self, cmd: &Command) {
        let params = &*self.params;
        let m = &params.machine;
        let dt = params.dt_s;
        let s = &mut self.state;

        // Valves: spools lag their commands; deadband gives the metering opening.
        s.boom_spool = advance_spool(self.derived.spool_fraction[0], s.boom_spool, cmd.boom);
        s.bucket_spool = advance_spool(self.derived.spool_fraction[1], s.bucket_spool, cmd.bucket);
        let boom_open = opening(s.boom_spool, s.boom_deadband);
        let bucket_open = opening(s.bucket_spool, s.bucket_deadband);

        // Pile engagement at the lip (pile frame = machine frame shifted by x); the
        // mobilised curl resistance cannot exceed what the material can give here.
        let pose = s.pose;
        let to_pile = Vector2::new(s.x, 0.0);
        let lip_pile = pose.lip + to_pile;
        let eng = self.pile.engagement(lip_pile, m.bucket.width_m);
        let limit = if eng.in_pile && eng.measured.is_none() { eng.curl_resistance_n } else { 0.0 };
        s.curl_mobilised = s.curl_mobilised.clamp(-limit, limit);
        let floor = self.pile.floor().clone();

        // Loads on the cylinders from weights, pile and floor (statics).
        let carried = if self.pile.simulates_contents() { 0.0 } else { s.mass };
        let loads = cylinder_loads(m, &pose, s, carried, &eng, &floor, self.derived.lip_radius);

        // Supply and cylinders, solved together.
        let engine_speed = m.engine.speed(cmd.throttle);
        let acts = [
            Actuator {
                cylinder: &m.boom_cylinder,
                opening: boom_open,
                flow_coefficient: m.boom_valve.flow_coefficient,
                load: loads.boom,
                extension: s.boom_ext,
            },
            Actuator {
                cylinder: &m.bucket_cylinder,
                opening: bucket_open,
                flow_coefficient: m.bucket_valve.flow_coefficient,
                load: loads.bucket,
                extension: s.bucket_ext,
            },
        ];
        let (supply_pa, [boom_sol, bucket_sol]) = supply::solve(&m.supply, engine_speed, m.tank_pressure_pa, &acts);
        // The pile's share of the bucket cylinder's force is its resistance to curl.
        let curl_cyl = if eng.in_pile { bucket_sol.force - loads.bucket_without_pile } else { 0.0 };
        let curl_lip = curl_cyl / loads.lip_lever;
        s.curl_force = if eng.measured.is_some() { Vector2::zeros() } else { -curl_lip * loads.curl_tangent };

        // Axle loads and the drive along the ground.
        let ratio = engine_speed / m.engine.max_speed_rad_s;
        let engine_force = m.drivetrain.engine_force(cmd.gear, ratio, s.wheel_speed);
        let brake = cmd.brake * m.drivetrain.brake_force_max_n;
        let ground = GroundForces {
            wheel_force: drivetrain::wheel_force(engine_force, brake),
            brake_capacity: brake,
            traction_peak: floor.tyre_friction_peak * (loads.front_axle + loads.rear_axle),
            traction_slide: floor.tyre_friction_slide * (loads.front_axle + loads.rear_axle),
            rolling: floor.rolling_resistance * (loads.front_axle + loads.rear_axle),
            // A measured reaction resists forward motion with its rearward part.
            pile_static: match eng.measured {
                Some(w) => (-w.force.x).max(0.0),
                None if eng.in_pile => eng.penetration_resistance_n,
                None => 0.0,
            },
            pile_damping: if eng.in_pile && eng.measured.is_none() { eng.penetration_damping } else { 0.0 },
            floor_friction: floor.steel_friction * loads.floor_force,
            mass: m.total_mass() + s.mass,
        };
        let drive = drivetrain::advance(&ground, s.speed, dt);
        s.pile_force = if eng.in_pile { drive.pile_force } else { 0.0 };
        s.wheel_speed = if drive.slipping { m.drivetrain.converter_speed(cmd.gear, ratio, drive.traction_force) } else { drive.speed };
        s.floor_limit = loads.floor_limit;

        // Integrate (semi-implicit: positions move with the new velocities).
        s.speed = drive.speed;
        s.x += s.speed * dt;
        s.boom_ext = (s.boom_ext + boom_sol.velocity * dt).clamp(0.0, m.boom_cylinder.stroke_m);
        s.bucket_ext = (s.bucket_ext + bucket_sol.velocity * dt).clamp(0.0, m.bucket_cylinder.stroke_m);
        let next = m.linkage.pose_with(&self.derived.linkage, s.boom_ext, s.bucket_ext);
        // Dahl model: the resistance follows the lip's travel along its curl arc,
        // approaching the limit over `curl_mobilisation_m` of travel, so a reversal
        // unloads the material gradually instead of flipping the force at once.
        let arc = (next.curl_angle - pose.curl_angle) * self.derived.lip_radius;
        if arc != 0.0 && limit > 0.0 {
            let target = limit * arc.signum();
            s.curl_mobilised = target + (s.curl_mobilised - target) * (-arc.abs() / self.derived.curl_mobilisation).exp();
        }

        // Bucket contents: capture from the pile, spill over capacity.
        let room = m.bucket.capacity(next.bucket_pitch) - s.volume;
        let sweep = Sweep {
            lip_from: lip_pile,
            lip_to: next.lip + Vector2::new(s.x, 0.0),
            floor_dir: next.floor_dir,
            curl_arc_m: (next.curl_angle - pose.curl_angle).max(0.0) * self.derived.lip_radius,
            width_m: m.bucket.width_m,
            opening_height_m: m.bucket.opening_height_m,
            room_m3: room,
        };
        let got = self.pile.capture(&sweep);
        s.volume += got.volume_m3;
        s.mass += got.mass_kg;
        let capacity = m.bucket.capacity(next.bucket_pitch);
        if s.volume > capacity && !self.pile.simulates_contents() {
            let spill = (s.volume - capacity) * (dt / SPILL_TIME_S).min(1.0);
            s.mass -= spill * s.mass / s.volume;
            s.volume -= spill;
        }
        s.pose = next;
        s.time += dt;
        s.boom_sol = boom_sol;
        s.bucket_sol = bucket_sol;

        s.truth = Truth {
            machine_x_m: s.x,
            machine_speed_mps: s.speed,
            lip_x_m: next.lip.x + s.x,
            lip_z_m: next.lip.y,
            bucket_pitch_rad: next.bucket_pitch,
            boom_angle_rad: next.boom_angle,
            boom_extension_m: s.boom_ext,
            bucket_extension_m: s.bucket_ext,
            boom_velocity_mps: boom_sol.velocity,
            bucket_velocity_mps: bucket_sol.velocity,
            boom_force_n: boom_sol.force,
            bucket_force_n: bucket_sol.force,
            supply_pa,
            payload_kg: s.mass,
            payload_m3: s.volume,
            pile_force_n: s.pile_force,
            curl_force_n: curl_lip,
            floor_force_n: loads.floor_force,
            front_axle_n: loads.front_axle,
            rear_axle_n: loads.rear_axle,
            front_lifted: loads.front_lifted,
            traction_n: drive.traction_force,
            wheel_slip: drive.slipping,
            boom_relieving: boom_sol.relieving,
            boom_stalled: boom_sol.stalled,
            bucket_stalled: bucket_sol.stalled,
            depth_m: eng.depth_m,
            penetration_m: eng.penetration_m,
            in_pile: eng.in_pile,
            oversize_contact: eng.oversize,
            settled: self.pile.settled(),
            boom_deadband: s.boom_deadband,
            bucket_deadband: s.bucket_deadband,
        };
        sample_sensors(m, s, engine_speed, cmd);
        s.ended = check_state(s);
    }
}

/// Loads on both cylinders and on the axles for the current pose.
struct Loads {
    boom: Load,
    bucket: Load,
    /// The bucket cylinder's load without the pile's curl resistance [N].
    bucket_without_pile: f64,
    /// Lip radius over bucket arm: lip force -> bucket cylinder force [-].
    lip_lever: f64,
    /// Unit direction the lip moves when the bucket curls back.
    curl_tangent: Vector2<f64>,
    floor_force: f64,
    floor_limit: f64,
    front_axle: f64,
    rear_axle: f64,
    front_lifted: bool,
}

/// `carried_kg` is the payload whose weight the plant adds (zero when the pile
/// simulates the bucket's contents: their weight is in the measured reaction).
fn cylinder_loads(
    m: &MachineParams,
    pose: &Pose,
    s: &State,
    carried_kg: f64,
    eng: &Engagement,
    floor: &crate::pile::FloorParams,
    lip_radius: f64,
) -> Loads {
    let w_boom = Vector2::new(0.0, -m.body.boom_mass_kg * G);
    let w_bucket = Vector2::new(0.0, -m.body.bucket_mass_kg * G);
    let w_load = Vector2::new(0.0, -carried_kg * G);

    // Pile reaction to penetration: back, and down by rock-on-steel friction, acting
    // at the centre of pressure on the floor, a third of the engaged height up. A
    // measured reaction replaces it (force at the lip plus a moment).
    let measured = eng.measured.unwrap_or_default();
    let f_pen = if eng.measured.is_some() { Vector2::zeros() } else { Vector2::new(-s.pile_force, -eng.tool_friction * s.pile_force) };
    let up = Vector2::new(-pose.floor_dir.y, pose.floor_dir.x);
    let engaged = eng.depth_m.clamp(0.0, m.bucket.opening_height_m);
    let p_pen = pose.lip + (pose.heel - pose.lip) * m.bucket.pressure_centre_fraction + up * (engaged / 3.0);
    // Floor: the lower of lip and heel presses into it, up to what lifts the front axle.
    let contact = if pose.lip.y <= pose.heel.y { pose.lip } else { pose.heel };
    let floor_force = (-contact.y * floor.stiffness_n_per_m).clamp(0.0, s.floor_limit);
    // Friction opposes sliding along the floor; none at rest (f64::signum(0) is 1).
    let sliding = if s.speed > 0.0 {
        1.0
    } else if s.speed < 0.0 {
        -1.0
    } else {
        0.0
    };
    let f_floor = Vector2::new(-floor.steel_friction * floor_force * sliding, floor_force);

    let r_lip = pose.lip - pose.bucket_pivot;
    let curl_tangent = Vector2::new(-r_lip.y, r_lip.x) / lip_radius;

    // Bucket: torques about the bucket pivot; the cylinder must supply the opposite.
    let kp = pose.bucket_pivot;
    let tau_bucket = torque(pose.bucket_cg - kp, w_bucket)
        + torque(pose.load_cg - kp, w_load)
        + torque(p_pen - kp, f_pen)
        + torque(contact - kp, f_floor);
    let lip_lever = lip_radius / pose.bucket_arm;
    let bucket_without_pile = -tau_bucket / pose.bucket_arm;
    // The pile's resistance to curl: mobilised (laws) or measured, as a cylinder force.
    let curl_load = s.curl_mobilised * lip_lever - (measured.moment_at_lip + torque(pose.lip - kp, measured.force)) / pose.bucket_arm;
    let bucket = Load {
        force: bucket_without_pile + curl_load,
        resistance: 0.0,
        damping: if eng.in_pile { eng.curl_damping * lip_lever * lip_lever } else { 0.0 },
    };

    // Boom: torques about the boom pivot of everything the boom carries; the pile's
    // curl reaction is last step's (it depends on the bucket's solution).
    let bp = m.linkage.boom_pivot();
    let tau_boom = torque(pose.boom_cg - bp, w_boom)
        + torque(pose.bucket_cg - bp, w_bucket)
        + torque(pose.load_cg - bp, w_load)
        + torque(p_pen - bp, f_pen)
        + torque(pose.lip - bp, s.curl_force)
        + torque(contact - bp, f_floor)
        + measured.moment_at_lip
        + torque(pose.lip - bp, measured.force);
    let boom = Load { force: -tau_boom / pose.boom_arm, resistance: 0.0, damping: 0.0 };

    // Axle loads: moments about the rear tyre contact.
    let xr = -m.body.wheelbase_m;
    let wb = m.body.wheelbase_m;
    let weights = m.body.mass_kg * G * (m.body.cg_x_m - xr)
        + m.body.boom_mass_kg * G * (pose.boom_cg.x - xr)
        + m.body.bucket_mass_kg * G * (pose.bucket_cg.x - xr)
        + carried_kg * G * (pose.load_cg.x - xr);
    let total_weight = (m.total_mass() + carried_kg) * G - measured.force.y;
    let f_lip = s.curl_force;
    let rear = Vector2::new(xr, 0.0);
    let front_without_floor = (weights - (pose.lip.x - xr) * f_lip.y + pose.lip.y * f_lip.x - (p_pen.x - xr) * f_pen.y
        + p_pen.y * f_pen.x
        + measured.moment_at_lip
        + torque(pose.lip - rear, measured.force))
        / wb;
    // The floor can push up only until the front wheels leave the ground.
    let floor_limit = (front_without_floor * wb / (contact.x - xr)).max(0.0);
    let front_raw = front_without_floor - (contact.x - xr) * f_floor.y / wb + contact.y * f_floor.x / wb;
    let total = total_weight - f_lip.y - f_pen.y - f_floor.y;
    let front_axle = front_raw.max(0.0);
    Loads {
        boom,
        bucket,
        bucket_without_pile,
        lip_lever,
        curl_tangent,
        floor_force,
        floor_limit,
        front_axle,
        rear_axle: (total - front_axle).max(0.0),
        front_lifted: front_raw <= 1.0,
    }
}

fn sample_sensors(m: &MachineParams, s: &mut State, engine_speed: f64, cmd: &Command) {
    let sp = &m.sensors;
    let t = s.time;
    let r = &mut s.readings;
    r.time_s = t;
    r.gear = cmd.gear;
    if t + 1e-9 >= s.clock.extension {
        r.boom_extension_m = s.boom_ext + sp.extension_noise_m * s.noise.normal();
        r.bucket_extension_m = s.bucket_ext + sp.extension_noise_m * s.noise.normal();
        r.boom_angle_rad = s.pose.boom_angle + sp.angle_noise_rad * s.noise.normal();
        r.extension_time_s = t;
        s.clock.extension += 1.0 / sp.extension_rate_hz;
    }
    if t + 1e-9 >= s.clock.pressure {
        r.boom_cap_pa = s.boom_sol.cap_pa + sp.pressure_noise_pa * s.noise.normal();
        r.boom_rod_pa = s.boom_sol.rod_pa + sp.pressure_noise_pa * s.noise.normal();
        r.bucket_cap_pa = s.bucket_sol.cap_pa + sp.pressure_noise_pa * s.noise.normal();
        r.bucket_rod_pa = s.bucket_sol.rod_pa + sp.pressure_noise_pa * s.noise.normal();
        r.boom_force = sp.force_scale * (r.boom_cap_pa * m.boom_cylinder.cap_area() - r.boom_rod_pa * m.boom_cylinder.rod_area());
        r.bucket_force = sp.force_scale * (r.bucket_cap_pa * m.bucket_cylinder.cap_area() - r.bucket_rod_pa * m.bucket_cylinder.rod_area());
        r.payload_estimate_kg = m.weighing.payload(r.boom_force);
        r.pressure_time_s = t;
        s.clock.pressure += 1.0 / sp.pressure_rate_hz;
    }
    if t + 1e-9 >= s.clock.speed {
        r.wheel_speed_mps = s.wheel_speed + sp.speed_noise_mps * s.noise.normal();
        r.engine_speed_rad_s = engine_speed;
        s.clock.speed += 1.0 / sp.speed_rate_hz;
    }
}

fn check_state(s: &State) -> Option<EndReason> {
    let values = [
        s.x,
        s.speed,
        s.boom_ext,
        s.bucket_ext,
        s.mass,
        s.volume,
        s.pile_force,
        s.boom_sol.force,
        s.bucket_sol.force,
        s.boom_sol.cap_pa,
        s.bucket_sol.cap_pa,
    ];
    if values.iter().any(|v| !v.is_finite()) {
        return Some(EndReason::NonFinite);
    }
    if s.x.abs() > 200.0 || s.speed.abs() > 30.0 || s.mass < -1.0 || s.boom_sol.cap_pa.abs() > 1e9 {
        return Some(EndReason::Diverged);
    }
    None
}

fn initial_state<P: Pile>(params: &PlantParams, initial: &InitialParams, pile: &P, seed: u64) -> State {
    let m = &params.machine;
    let mut rng = Rng::stream(seed, 0xDEAD);
    let mut deadband = |v: &crate::hydraulic_valve::ValveParams| (v.deadband + v.deadband_sd * rng.normal()).clamp(0.0, 0.85);
    let boom_deadband = deadband(&m.boom_valve);
    let bucket_deadband = deadband(&m.bucket_valve);
    let boom_ext = initial.boom_extension_m.clamp(0.0, m.boom_cylinder.stroke_m);
    let bucket_ext = initial.bucket_extension_m.clamp(0.0, m.bucket_cylinder.stroke_m);
    let pose = m.linkage.pose(boom_ext, bucket_ext);
    let x = -initial.lip_to_toe_m.clamp(0.0, 50.0) - pose.lip.x;
    let mut s = State {
        time: 0.0,
        time_debt: 0.0,
        x,
        speed: 0.0,
        wheel_speed: 0.0,
        boom_ext,
        bucket_ext,
        boom_spool: 0.0,
        bucket_spool: 0.0,
        boom_deadband,
        bucket_deadband,
        volume: 0.0,
        mass: 0.0,
        pose,
        pile_force: 0.0,
        curl_force: Vector2::zeros(),
        curl_mobilised: 0.0,
        floor_limit: f64::INFINITY,
        boom_sol: Solution::default(),
        bucket_sol: Solution::default(),
        noise: Rng::stream(seed, 0x5E45),
        clock: SampleClock::default(),
        readings: Readings::default(),
        truth: Truth::default(),
        ended: None,
    };
    // Settle the hydraulics at rest so the first readings are the holding pressures.
    let floor = pile.floor().clone();
    let loads = cylinder_loads(m, &pose, &s, 0.0, &Engagement::default(), &floor, m.linkage.lip_radius());
    s.floor_limit = loads.floor_limit;
    s.boom_sol = crate::hydraulic_cylinder::solve(&m.boom_cylinder, &idle_drive(m), &loads.boom, s.boom_ext);
    s.bucket_sol = crate::hydraulic_cylinder::solve(&m.bucket_cylinder, &idle_drive(m), &loads.bucket, s.bucket_ext);
    s.truth = Truth {
        machine_x_m: x,
        lip_x_m: pose.lip.x + x,
        lip_z_m: pose.lip.y,
        bucket_pitch_rad: pose.bucket_pitch,
        boom_angle_rad: pose.boom_angle,
        boom_extension_m: s.boom_ext,
        bucket_extension_m: s.bucket_ext,
        boom_force_n: s.boom_sol.force,
        bucket_force_n: s.bucket_sol.force,
        supply_pa: m.supply.max_pressure(),
        floor_force_n: loads.floor_force,
        front_axle_n: loads.front_axle,
        rear_axle_n: loads.rear_axle,
        front_lifted: loads.front_lifted,
        settled: pile.settled(),
        boom_deadband,
        bucket_deadband,
        ..Truth::default()
    };
    sample_sensors(m, &mut s, m.engine.idle_speed_rad_s, &Command::default());
    s
}

fn idle_drive(m: &MachineParams) -> crate::hydraulic_cylinder::Drive {
    crate::hydraulic_cylinder::Drive {
        opening: 0.0,
        flow_coefficient: 0.0,
        supply_pa: m.supply.max_pressure(),
        tank_pa: m.tank_pressure_pa,
    }
}

/// Physical boom cylinder force holding `payload_kg` at rest in free space at the
/// given extensions [N]: what the weighing calibration relates to payload.
pub fn static_boom_force(m: &MachineParams, boom_extension: f64, bucket_extension: f64, payload_kg: f64) -> f64 {
    let pose = m.linkage.pose(boom_extension, bucket_extension);
    let bp = m.linkage.boom_pivot();
    let tau = torque(pose.boom_cg - bp, Vector2::new(0.0, -m.body.boom_mass_kg * G))
        + torque(pose.bucket_cg - bp, Vector2::new(0.0, -m.body.bucket_mass_kg * G))
        + torque(pose.load_cg - bp, Vector2::new(0.0, -payload_kg * G));
    -tau / pose.boom_arm
}

/// The weighing calibration a technician would find by weighing an empty bucket and
/// `reference_kg` at the machine's weighing pose, in sensed-force units.
pub fn calibrate_weighing(m: &MachineParams, reference_kg: f64) -> (f64, f64) {
    let w = &m.weighing;
    let f0 = m.sensors.force_scale * static_boom_force(m, w.boom_extension_m, w.bucket_extension_m, 0.0);
    let f1 = m.sensors.force_scale * static_boom_force(m, w.boom_extension_m, w.bucket_extension_m, reference_kg);
    (f0, (f1 - f0) / reference_kg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{machine_preset, pile_preset};

    #[test]
    fn a_non_finite_state_ends_the_episode_with_a_reason() {
        let params = PlantParams::new(machine_preset("r520s").unwrap(), pile_preset("queens_limestone").unwrap());
        let mut plant = Plant::new(params, 1).unwrap();
        plant.step(&Command::default(), 0.1).unwrap();
        // Corrupt the state as a numerical blow-up would.
        plant.state.speed = f64::NAN;
        plant.step(&Command::default(), 0.1).unwrap();
        assert_eq!(plant.ended(), Some(EndReason::NonFinite));
        let err = plant.step(&Command::default(), 0.1).unwrap_err();
        assert_eq!(err, StepError::Ended(EndReason::NonFinite));
        assert!(err.to_string().contains("non-finite") && err.to_string().contains("reset"), "{err}");
        plant.reset(1);
        assert!(plant.step(&Command::default(), 0.1).is_ok());
    }
}
