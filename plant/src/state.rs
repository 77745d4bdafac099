//! Everything about a plant that evolves, and the state an episode starts from: the
//! machine at its start pose, hydraulics settled at rest holding the boom and bucket,
//! this episode's valve deadbands, the first sensor samples.

use nalgebra::Vector2;

use crate::bucket::BucketParams;
use crate::bucket_heap::{HeapTable, Section};
use crate::command::Command;
use crate::coupling::PileCoupling;
use crate::error::EndReason;
use crate::ground::{Frame, Ground};
use crate::hydraulic_cylinder::{self, Drive, Solution};
use crate::hydraulic_valve::ValveParams;
use crate::linkage::{LinkageCache, Pose};
use crate::loads::{FloorContact, LoadState, cylinder_loads};
use crate::machine::MachineParams;
use crate::pile::{Engagement, Pile};
use crate::plant_params::{InitialParams, PlantParams};
use crate::rest::{Inputs, Resting};
use crate::rng::Rng;
use crate::sensors::{self, Readings, SampleClock};
use crate::streams;
use crate::truth::Truth;
use crate::variation::Variation;

/// Constants derived once from the parameters for the stepping hot path.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Derived {
    /// Linkage constants.
    pub linkage: LinkageCache,
    /// Boom and bucket spool lag per step [-].
    pub spool_fraction: [f64; 2],
    /// The same over a free-air step (`PlantParams::free_air_steps` steps) [-].
    pub free_air_spool_fraction: [f64; 2],
    /// Bucket pivot to lip [m].
    pub lip_radius: f64,
    /// Lip travel over which the curl resistance mobilises [m].
    pub curl_mobilisation: f64,
    /// Bucket floor, lip to heel [m].
    pub floor_length: f64,
    /// What the bucket's geometry holds by pitch, when it has a profile.
    pub heap: Option<HeapTable>,
}

impl Derived {
    pub fn new(p: &PlantParams) -> Self {
        let m = &p.machine;
        let floor_length = m.bucket_floor_length();
        Derived {
            heap: m.bucket.profile.map(|profile| {
                let section = Section::new(floor_length, m.bucket.opening_height_m, &profile);
                HeapTable::new(&section, m.bucket.width_m, p.pile.face_angle_rad)
            }),
            linkage: m.linkage.cache(),
            lip_radius: m.linkage.lip_radius(),
            curl_mobilisation: p.pile.curl_mobilisation_m,
            floor_length,
            spool_fraction: [m.boom_valve.spool_step_fraction(p.dt_s), m.bucket_valve.spool_step_fraction(p.dt_s)],
            free_air_spool_fraction: {
                let dt = p.dt_s * p.free_air_steps as f64;
                [m.boom_valve.spool_step_fraction(dt), m.bucket_valve.spool_step_fraction(dt)]
            },
        }
    }

    /// Volume the bucket holds at a pitch before material spills [m^3]: its
    /// geometry's heap, or the linear rule.
    #[inline]
    pub fn capacity(&self, bucket: &BucketParams, pitch: f64) -> f64 {
        match &self.heap {
            Some(t) => t.at(pitch),
            None => bucket.linear_capacity(pitch),
        }
    }
}

/// Everything that evolves.
#[derive(Debug, Clone)]
pub(crate) struct State {
    pub time: f64,
    /// Requested time not yet simulated, carried between calls to `step` [s].
    pub time_debt: f64,
    pub x: f64,
    pub speed: f64,
    pub wheel_speed: f64,
    pub boom_ext: f64,
    pub bucket_ext: f64,
    pub boom_spool: f64,
    pub bucket_spool: f64,
    /// Servo outputs driving the boom and bucket spools (through their backlash).
    pub servo: [f64; 2],
    /// This episode's servo backlash, boom and bucket [-].
    pub backlash: [f64; 2],
    pub boom_deadband: f64,
    pub bucket_deadband: f64,
    pub volume: f64,
    pub mass: f64,
    pub pose: Pose,
    pub pile_force: f64,
    /// Elastic compression of the contact with the pile (negative: a gap) [m].
    pub compression: f64,
    pub curl_force: Vector2<f64>,
    /// Mobilised resistance of the material to curl at the lip [N]; positive resists
    /// curling back. Follows the lip's motion (Dahl model) up to the pile's limit.
    pub curl_mobilised: f64,
    pub floor_limit: f64,
    pub boom_sol: Solution,
    pub bucket_sol: Solution,
    pub noise: Rng,
    /// Multiplier of every sensor noise this episode [-].
    pub noise_scale: f64,
    /// Zero offsets of the boom and bucket extension sensors this episode [m].
    pub extension_bias: [f64; 2],
    /// Pressure sampling rate this episode [Hz].
    pub pressure_rate_hz: f64,
    /// The ground this episode.
    pub ground: Ground,
    pub clock: SampleClock,
    /// The readings as last brought up to date (`read_sensors`).
    pub readings: Readings,
    /// The samples taken since.
    pub pending: sensors::Pending,
    /// Whether the last steps left the state as they found it (`rest`).
    pub resting: Resting,
    /// Physics steps taken at rest since the reset.
    pub rest_steps: u64,
    /// Steps taken whole since the reset, a free-air step spanning several counted once.
    pub whole_steps: u64,
    pub truth: Truth,
    pub ended: Option<EndReason>,
}

impl State {
    /// What the statics need of this state.
    #[inline]
    pub fn load_state(&self) -> LoadState {
        LoadState {
            pile_force: self.pile_force,
            speed: self.speed,
            floor_limit: self.floor_limit,
            curl_mobilised: self.curl_mobilised,
            curl_force: self.curl_force,
        }
    }

    /// Samples every sensor group that is due at this state's time.
    #[inline]
    pub fn sample_sensors(&mut self, m: &MachineParams, engine_speed: f64, cmd: &Command) {
        let physical = sensors::Physical {
            time_s: self.time,
            boom_extension_m: self.boom_ext,
            bucket_extension_m: self.bucket_ext,
            boom_angle_rad: self.pose.boom_angle,
            boom: &self.boom_sol,
            bucket: &self.bucket_sol,
            wheel_speed_mps: self.wheel_speed,
            engine_speed_rad_s: engine_speed,
            gear: cmd.gear,
        };
        let instruments = self.instruments(m);
        sensors::sample(&instruments, &physical, &mut self.noise, &mut self.clock, &mut self.readings, &mut self.pending);
    }

    /// The bits of everything a physics step reads of the state but the valves
    /// (what `rest` compares). The pose is not among them: it is always the
    /// linkage's pose of the two extensions (`LinkageParams::pose_with`, at the start
    /// and after every step), so equal extensions give the same pose, bit for bit.
    #[inline]
    pub fn rest_inputs(&self) -> Inputs {
        Inputs::new([
            self.x,
            self.speed,
            self.wheel_speed,
            self.boom_ext,
            self.bucket_ext,
            self.volume,
            self.mass,
            self.pile_force,
            self.compression,
            self.curl_force.x,
            self.curl_force.y,
            self.curl_mobilised,
            self.floor_limit,
        ])
    }

    /// Brings the readings up to date with the samples taken since they last were
    /// (after the physics steps of a call, before anyone reads them).
    #[inline]
    pub fn read_sensors(&mut self, m: &MachineParams) {
        let instruments = self.instruments(m);
        sensors::read(&instruments, &mut self.pending, &mut self.readings);
    }

    #[inline]
    fn instruments<'a>(&self, m: &'a MachineParams) -> sensors::Instruments<'a> {
        sensors::Instruments {
            sensors: &m.sensors,
            boom_cylinder: &m.boom_cylinder,
            bucket_cylinder: &m.bucket_cylinder,
            weighing: &m.weighing,
            noise_scale: self.noise_scale,
            extension_bias: self.extension_bias,
            pressure_rate_hz: self.pressure_rate_hz,
        }
    }

    /// The line the machine's wheels stand on now.
    #[inline]
    pub fn frame(&self, m: &MachineParams) -> Frame {
        self.ground.frame(self.x, m.body.wheelbase_m)
    }

    /// Where the floor is under the lip and the heel (from the wheels' line `frame`),
    /// the spill on it, and what it carries.
    #[inline]
    pub fn floor_contact(&self, m: &MachineParams, d: &Derived, pose: &Pose, frame: &Frame) -> FloorContact {
        let g = &self.ground;
        FloorContact {
            lip_floor_m: g.relative(frame, pose.lip.x),
            heel_floor_m: g.relative(frame, pose.heel.x),
            lip_spill_m: g.spill_at(self.x + pose.lip.x),
            heel_spill_m: g.spill_at(self.x + pose.heel.x),
            stiffness_n_per_m: g.stiffness_n_per_m,
            spill_capacity_n: g.spill_bearing_pa * m.bucket.width_m * d.floor_length / 3.0,
        }
    }

    /// A machine-frame point in the pile frame: along the ground from the toe, and
    /// height above the floor under it, whose height from the wheels' line is `floor`.
    #[inline]
    pub fn to_pile(&self, p: Vector2<f64>, floor: f64) -> Vector2<f64> {
        Vector2::new(self.x + p.x - self.ground.toe_x, p.y - floor)
    }

    /// `to_pile` with the floor under the point looked up on the wheels' line `frame`.
    #[inline]
    pub fn point_to_pile(&self, p: Vector2<f64>, frame: &Frame) -> Vector2<f64> {
        self.to_pile(p, self.ground.relative(frame, p.x))
    }
}

/// The state an episode from `seed` starts in, at `initial` (held to the strokes and
/// to [0, 50] m from the toe), with `variation`'s spreads.
pub(crate) fn initial_state<P: Pile>(params: &PlantParams, initial: &InitialParams, pile: &P, seed: u64, variation: &Variation) -> State {
    let m = &params.machine;
    let mut rng = Rng::stream(seed, streams::VALVE_DEADBAND);
    let mut deadband = |v: &ValveParams| (v.deadband + v.deadband_sd * variation.entry * rng.normal()).clamp(0.0, 0.85);
    let boom_deadband = deadband(&m.boom_valve);
    let bucket_deadband = deadband(&m.bucket_valve);
    let mut bias = Rng::stream(seed, streams::SENSOR_BIAS);
    let bias_sd = m.sensors.extension_bias_sd_m * variation.entry;
    let extension_bias = [bias_sd * bias.normal(), bias_sd * bias.normal()];
    let alt = m.sensors.pressure_rate_alt_hz > 0.0
        && Rng::stream(seed, streams::SENSOR_RATE).uniform() < m.sensors.pressure_rate_alt_probability * variation.sensors.min(1.0);
    let pressure_rate_hz = if alt { m.sensors.pressure_rate_alt_hz } else { m.sensors.pressure_rate_hz };
    // A simulated pile has its own floor; the reduced pile stands on the drawn ground.
    let ground = if pile.has_bodies() { Ground::flat(pile.floor()) } else { Ground::draw(pile.floor(), &params.pile, seed, variation) };
    let boom_ext = initial.boom_extension_m.clamp(0.0, m.boom_cylinder.stroke_m);
    let bucket_ext = initial.bucket_extension_m.clamp(0.0, m.bucket_cylinder.stroke_m);
    let pose = m.linkage.pose(boom_ext, bucket_ext);
    let x = -initial.lip_to_toe_m.clamp(0.0, 50.0) - pose.lip.x;
    let backlash = [m.boom_valve.servo_backlash * variation.entry, m.bucket_valve.servo_backlash * variation.entry];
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
        servo: [0.0; 2],
        backlash,
        boom_deadband,
        bucket_deadband,
        volume: 0.0,
        mass: 0.0,
        pose,
        pile_force: 0.0,
        compression: 0.0,
        curl_force: Vector2::zeros(),
        curl_mobilised: 0.0,
        floor_limit: f64::INFINITY,
        boom_sol: Solution::default(),
        bucket_sol: Solution::default(),
        noise: Rng::stream(seed, streams::SENSOR_NOISE),
        noise_scale: variation.sensors,
        extension_bias,
        pressure_rate_hz,
        ground,
        clock: SampleClock::default(),
        readings: Readings::default(),
        pending: sensors::Pending::default(),
        resting: Resting::No,
        rest_steps: 0,
        whole_steps: 0,
        truth: Truth::default(),
        ended: None,
    };
    // Settle the hydraulics at rest so the first readings are the holding pressures.
    let floor = pile.floor().clone();
    let coupling = PileCoupling::of(&Engagement::default());
    let frame = s.frame(m);
    let contact = s.floor_contact(m, &Derived::new(params), &pose, &frame);
    let loads = cylinder_loads(m, &pose, &s.load_state(), 0.0, &Engagement::default(), &coupling, &floor, &contact, m.linkage.lip_radius());
    s.floor_limit = loads.floor_limit;
    s.boom_sol = hydraulic_cylinder::solve(&m.boom_cylinder, &idle_drive(m), &loads.boom, s.boom_ext);
    s.bucket_sol = hydraulic_cylinder::solve(&m.bucket_cylinder, &idle_drive(m), &loads.bucket, s.bucket_ext);
    let lip = s.to_pile(pose.lip, contact.lip_floor_m);
    s.truth = Truth {
        machine_x_m: x,
        lip_x_m: lip.x,
        lip_z_m: lip.y,
        bucket_pitch_rad: pose.bucket_pitch,
        boom_angle_rad: pose.boom_angle,
        boom_extension_m: s.boom_ext,
        bucket_extension_m: s.bucket_ext,
        boom_force_n: s.boom_sol.force,
        bucket_force_n: s.bucket_sol.force,
        supply_pa: m.supply.max_pressure(),
        floor_force_n: loads.floor_force,
        spill_force_n: loads.spill_force,
        front_axle_n: loads.front_axle,
        rear_axle_n: loads.rear_axle,
        front_lifted: loads.front_lifted,
        settled: pile.settled(),
        boom_deadband,
        bucket_deadband,
        ..Truth::default()
    };
    s.sample_sensors(m, m.engine.idle_speed_rad_s, &Command::default());
    s.read_sensors(m);
    s
}

/// Valves closed, supply at its highest: how the cylinders hold a load at rest.
fn idle_drive(m: &MachineParams) -> Drive {
    Drive { opening: 0.0, flow_coefficient: 0.0, supply_pa: m.supply.max_pressure(), tank_pa: m.tank_pressure_pa }
}
