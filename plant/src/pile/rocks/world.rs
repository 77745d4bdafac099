//! The rapier3d world of a rock pile: fragments, floor, walls, and the bucket, with
//! the collision groups that keep the bucket out of the floor (the machine model
//! owns bucket-floor contact). Frame: x from the pile's toe into the pile, y across,
//! z up; the plant's 2-D pile frame is its x-z plane.

use rapier3d::prelude::*;

/// Fragments.
pub const ROCKS: Group = Group::GROUP_1;
/// Floor and walls.
pub const GROUND: Group = Group::GROUP_2;
/// The bucket.
pub const BUCKET: Group = Group::GROUP_3;
/// A multiscale pile's continuum surface (touches only fragments' feet).
pub const SURFACE: Group = Group::GROUP_4;
/// The balls a multiscale pile's fragments rest on the continuum with.
pub const FEET: Group = Group::GROUP_5;

/// One fragment's handles and what is fixed about it.
#[derive(Debug, Clone, Copy)]
pub struct FragmentRecord {
    /// Its body.
    pub body: RigidBodyHandle,
    /// Its collider.
    pub collider: ColliderHandle,
    /// Equivalent diameter [m].
    pub size_m: f64,
    /// True for the preset's oversize fragments.
    pub oversize: bool,
    /// True when frozen (fixed) because it lies beyond the dig zone.
    pub frozen: bool,
    /// The balls it rests on a multiscale pile's continuum with (none in the rock pile).
    pub feet: Option<ColliderHandle>,
}

/// All rapier state of one pile, clonable so a settled pile is its own snapshot.
pub struct RockWorld {
    /// Gravity [m/s^2].
    pub gravity: Vector,
    /// Step and solver settings.
    pub integration: IntegrationParameters,
    /// rapier's islands.
    pub islands: IslandManager,
    /// Broad phase.
    pub broad_phase: BroadPhaseBvh,
    /// Narrow phase (contacts, warm-start impulses).
    pub narrow_phase: NarrowPhase,
    /// Bodies.
    pub bodies: RigidBodySet,
    /// Colliders.
    pub colliders: ColliderSet,
    /// Joints (none are used; rapier's step needs the set).
    pub impulse_joints: ImpulseJointSet,
    /// Multibody joints (none).
    pub multibody_joints: MultibodyJointSet,
    /// Soft bodies (none).
    pub soft_bodies: SoftBodySet,
    /// Fragments in insertion order.
    pub fragments: Vec<FragmentRecord>,
    pipeline: PhysicsPipeline,
    ccd: CCDSolver,
}

impl RockWorld {
    /// An empty world with gravity along -z, stepping `dt_s` in `substeps`.
    pub fn new(dt_s: f64, substeps: usize) -> Self {
        let integration = IntegrationParameters { dt: dt_s as f32, num_solver_iterations: substeps, ..IntegrationParameters::default() };
        RockWorld {
            gravity: Vector::new(0.0, 0.0, -9.81),
            integration,
            islands: IslandManager::new(),
            broad_phase: BroadPhaseBvh::default(),
            narrow_phase: NarrowPhase::new(),
            bodies: RigidBodySet::new(),
            colliders: ColliderSet::new(),
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints: MultibodyJointSet::new(),
            soft_bodies: SoftBodySet::new(),
            fragments: Vec::new(),
            pipeline: PhysicsPipeline::new(),
            ccd: CCDSolver::new(),
        }
    }

    /// Advances one physics step.
    pub fn step(&mut self) {
        self.pipeline.step(
            self.gravity,
            &self.integration,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.soft_bodies,
            &mut self.ccd,
            &(),
            &(),
        );
    }

    /// Adds a fixed cuboid of the ground group (floor or wall) centred at `centre`.
    pub fn add_ground_box(&mut self, centre: Vector, half: Vector, friction: f64) {
        self.add_ground(SharedShape::cuboid(half.x, half.y, half.z), Pose::from_translation(centre), friction);
    }

    /// Adds a fixed shape of the ground group at `pose`; returns its collider.
    pub fn add_ground(&mut self, shape: SharedShape, pose: Pose, friction: f64) -> ColliderHandle {
        self.add_fixed(shape, pose, friction, InteractionGroups::new(GROUND, ROCKS, InteractionTestMode::And))
    }

    /// Adds the enclosure a pile is built in: a floor reaching 30 m past `back_x_m`,
    /// side walls `width_m` apart centred on y = 0, and a back wall at `back_x_m`,
    /// the walls four times `height_m` tall.
    pub fn add_enclosure(&mut self, width_m: f64, back_x_m: f64, height_m: f64, friction: f64) {
        let (w, back, h) = (width_m, back_x_m, height_m);
        let reach = back + 30.0;
        self.add_ground_box(Vector::new(0.0, 0.0, -0.5), Vector::new(reach as f32, (w + 2.0) as f32, 0.5), friction);
        for side in [-1.0, 1.0] {
            let y = side * (0.5 * w + 0.5);
            self.add_ground_box(
                Vector::new(0.5 * back as f32, y as f32, 2.0 * h as f32),
                Vector::new(reach as f32, 0.5, 2.0 * h as f32),
                friction,
            );
        }
        self.add_ground_box(
            Vector::new((back + 0.5) as f32, 0.0, 2.0 * h as f32),
            Vector::new(0.5, (0.5 * w + 1.0) as f32, 2.0 * h as f32),
            friction,
        );
    }

    /// Adds a fragment of `shape` at `pose`, damped by `damping_per_s` (linear and
    /// angular) while it is poured; returns its body and collider.
    pub fn add_fragment(
        &mut self,
        pose: Pose,
        shape: SharedShape,
        density: f64,
        friction: f64,
        damping_per_s: f32,
        can_sleep: bool,
    ) -> (RigidBodyHandle, ColliderHandle) {
        let body = self.bodies.insert(
            RigidBodyBuilder::dynamic().pose(pose).linear_damping(damping_per_s).angular_damping(damping_per_s).can_sleep(can_sleep),
        );
        let collider = ColliderBuilder::new(shape)
            .density(density as f32)
            .friction(friction as f32)
            .restitution(0.0)
            .collision_groups(InteractionGroups::new(ROCKS, Group::ALL, InteractionTestMode::And));
        (body, self.colliders.insert_with_parent(collider, body, &mut self.bodies))
    }

    /// Adds a fixed shape in `groups` at `pose`; returns its collider.
    pub fn add_fixed(&mut self, shape: SharedShape, pose: Pose, friction: f64, groups: InteractionGroups) -> ColliderHandle {
        let body = self.bodies.insert(RigidBodyBuilder::fixed().pose(pose));
        let collider = ColliderBuilder::new(shape).friction(friction as f32).restitution(0.0).collision_groups(groups);
        self.colliders.insert_with_parent(collider, body, &mut self.bodies)
    }

    /// Number of fragments that are dynamic and awake.
    pub fn awake_fragments(&self) -> usize {
        self.fragments.iter().filter(|f| self.bodies[f.body].is_dynamic() && !self.bodies[f.body].is_sleeping()).count()
    }

    /// Largest speed of any fragment [m/s].
    pub fn max_fragment_speed(&self) -> f64 {
        self.fragments.iter().map(|f| self.bodies[f.body].linvel().length() as f64).fold(0.0, f64::max)
    }
}

impl Clone for RockWorld {
    fn clone(&self) -> Self {
        RockWorld {
            gravity: self.gravity,
            integration: self.integration,
            islands: self.islands.clone(),
            broad_phase: self.broad_phase.clone(),
            narrow_phase: self.narrow_phase.clone(),
            bodies: self.bodies.clone(),
            colliders: self.colliders.clone(),
            impulse_joints: self.impulse_joints.clone(),
            multibody_joints: self.multibody_joints.clone(),
            soft_bodies: self.soft_bodies.clone(),
            fragments: self.fragments.clone(),
            // Workspaces only: rebuilt empty, they hold no state between steps.
            pipeline: PhysicsPipeline::new(),
            ccd: CCDSolver::new(),
        }
    }
}

impl std::fmt::Debug for RockWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RockWorld").field("fragments", &self.fragments.len()).field("bodies", &self.bodies.len()).finish()
    }
}
