//! The bucket in the rock world and its load cell.
//!
//! The bucket is a dynamic body with the machine's bucket mass, no gravity and no
//! damping, made of plates (floor, back, top guard, two tapered sides). Before every
//! physics step its velocity is set to carry it exactly onto the pose the hydraulic
//! model gives; whatever the rocks do to it during the step (normal and friction
//! impulses alike) changes that velocity. The load cell reads the change:
//! `F = m dv / dt`, `M = I dw / dt` about the centre of mass. This is exact for every
//! impulse the solver applies to the bucket and does not rely on joint impulses
//! (which hold the last substep only, and whose angular part rapier 0.36.1 reports
//! accumulated) nor on contact-pair totals (normal only).
//!
//! Bucket frame: origin at the lip, x along the floor out of the lip, z normal to the
//! floor into the bucket, y across.

use nalgebra::Vector2;
use rapier3d::prelude::*;

use super::world::{BUCKET, ROCKS, RockWorld};
use crate::pile::Wrench;

/// The bucket frame in the world for a lip at `lip` and a floor along `floor_dir`
/// (both in the pile's x-z plane).
pub fn bucket_pose(lip: Vector2<f64>, floor_dir: Vector2<f64>) -> Pose {
    let angle = (-floor_dir.y).atan2(floor_dir.x);
    Pose::from_parts(Vector::new(lip.x as f32, 0.0, lip.y as f32), Rotation::from_rotation_y(angle as f32))
}

/// True when `collider` (a fragment's) is in active contact with a plate of `bucket`.
pub fn touches(world: &RockWorld, collider: ColliderHandle, bucket: RigidBodyHandle) -> bool {
    world.narrow_phase.contact_pairs_with(collider).any(|pair| {
        let other = if pair.collider1 == collider { pair.collider2 } else { pair.collider1 };
        pair.has_any_active_contact() && world.colliders.get(other).and_then(|c| c.parent()) == Some(bucket)
    })
}

/// Shape of the bucket in the rock world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BucketShape {
    /// Lip to heel along the floor [m].
    pub floor_length_m: f64,
    /// Inside width [m].
    pub width_m: f64,
    /// Height of the back plate above the floor (the opening) [m].
    pub height_m: f64,
    /// Plate thickness [m].
    pub plate_m: f64,
    /// Mass [kg].
    pub mass_kg: f64,
    /// Rock-on-steel friction [-].
    pub friction: f64,
}

/// The bucket's body and its reading.
#[derive(Debug, Clone, Copy)]
pub struct LoadCell {
    /// The bucket body.
    pub body: RigidBodyHandle,
    /// Velocities set before the last step (linear, angular).
    commanded: (Vector, Vector),
    /// Reaction of the rocks on the bucket, world frame: force [N].
    pub force: Vector,
    /// Moment of the rocks about the bucket's centre of mass [N m].
    pub moment: Vector,
}

impl BucketShape {
    /// Inserts the bucket at `pose` (bucket frame in the world).
    pub fn insert(&self, world: &mut RockWorld, pose: Pose) -> LoadCell {
        let body = world
            .bodies
            .insert(RigidBodyBuilder::dynamic().pose(pose).gravity_scale(0.0).linear_damping(0.0).angular_damping(0.0).can_sleep(false));
        let (l, w, h, t) = (self.floor_length_m as f32, self.width_m as f32, self.height_m as f32, self.plate_m as f32);
        let steel = |c: ColliderBuilder| {
            c.friction(self.friction as f32).restitution(0.0).collision_groups(InteractionGroups::new(
                BUCKET,
                ROCKS,
                InteractionTestMode::And,
            ))
        };
        let half_w = 0.5 * w + t;
        let mut plates = vec![
            // Floor, below the floor line, from the lip to the heel.
            ColliderBuilder::cuboid(0.5 * l, half_w, 0.5 * t).translation(Vector::new(-0.5 * l, 0.0, -0.5 * t)),
            // Back, behind the heel, up to the opening height.
            ColliderBuilder::cuboid(0.5 * t, half_w, 0.5 * h + t).translation(Vector::new(-l - 0.5 * t, 0.0, 0.5 * h)),
            // Top guard, a third of the floor's length forward from the back.
            ColliderBuilder::cuboid(l / 6.0, half_w, 0.5 * t).translation(Vector::new(-l + l / 6.0, 0.0, h + 0.5 * t)),
        ];
        // Sides: tapered from the lip up to the top guard's front edge.
        for side in [-1.0f32, 1.0] {
            let y0 = side * 0.5 * w;
            let y1 = side * (0.5 * w + t);
            let mut pts = Vec::new();
            for y in [y0, y1] {
                pts.extend([Vector::new(0.0, y, -t), Vector::new(-l, y, -t), Vector::new(-l, y, h), Vector::new(-l + l / 3.0, y, h)]);
            }
            plates.push(ColliderBuilder::convex_hull(&pts).expect("a side plate spans a hull"));
        }
        // Mass split by plate volume so the total is the bucket's mass.
        let volumes: Vec<f32> = plates.iter().map(|p| p.shape.mass_properties(1.0).mass()).collect();
        let total: f32 = volumes.iter().sum();
        for p in plates {
            world.colliders.insert_with_parent(steel(p).density(self.mass_kg as f32 / total), body, &mut world.bodies);
        }
        LoadCell { body, commanded: (Vector::ZERO, Vector::ZERO), force: Vector::ZERO, moment: Vector::ZERO }
    }

    /// True when a world point lies in the space the bucket holds (between the
    /// sides, above the floor, behind the lip, up to 1.5 opening heights to count
    /// a heaped load). `world_to_bucket` is the inverse of the bucket's pose.
    pub fn holds(&self, world_to_bucket: &Pose, point: Vector) -> bool {
        let p = *world_to_bucket * point;
        self.holds_local(p.x as f64, p.y as f64, p.z as f64)
    }

    /// True when a point in the bucket frame (x, y, z) [m] lies in the space the
    /// bucket holds (as `holds`).
    pub fn holds_local(&self, x: f64, y: f64, z: f64) -> bool {
        let (l, w, h) = (self.floor_length_m, self.width_m, self.height_m);
        x <= 0.0 && x >= -l && y.abs() <= 0.5 * w && z >= 0.0 && z <= 1.5 * h
    }
}

/// Advances `world` by `seconds` in steps of `dt_s` with the bucket of `cell` (if
/// any) held where it is.
pub fn settle(world: &mut RockWorld, mut cell: Option<&mut LoadCell>, dt_s: f64, seconds: f64) {
    for _ in 0..(seconds / dt_s).round() as usize {
        if let Some(cell) = cell.as_deref_mut() {
            let pose = *world.bodies[cell.body].position();
            cell.drive(world, pose, dt_s as f32);
        }
        world.step();
    }
}

impl LoadCell {
    /// Sets the bucket's velocity to reach `target` (bucket frame in the world) at the
    /// end of a step of `dt` seconds.
    pub fn drive(&mut self, world: &mut RockWorld, target: Pose, dt: f32) {
        let body = &mut world.bodies[self.body];
        let local_com = body.mass_properties().local_mprops.local_com;
        let com = body.mass_properties().world_com;
        let target_com = target * local_com;
        let linvel = (target_com - com) / dt;
        let dq = target.rotation * body.rotation().inverse();
        let (axis, angle) = dq.to_axis_angle();
        let angle = if angle > std::f32::consts::PI { angle - 2.0 * std::f32::consts::PI } else { angle };
        let angvel = axis * (angle / dt);
        body.set_linvel(linvel, true);
        body.set_angvel(angvel, true);
        self.commanded = (linvel, angvel);
    }

    /// Reads the rocks' reaction after a step of `dt` seconds.
    pub fn read(&mut self, world: &RockWorld, dt: f32) {
        let body = &world.bodies[self.body];
        let mp = body.mass_properties();
        let mass = mp.local_mprops.mass();
        self.force = (body.linvel() - self.commanded.0) * (mass / dt);
        let r = Matrix::from_quat(*body.rotation());
        let inertia = r * mp.local_mprops.reconstruct_inertia_matrix() * r.transpose();
        self.moment = inertia * ((body.angvel() - self.commanded.1) / dt);
    }

    /// The last reading in the pile's plane: the force, and the moment about the lip
    /// of `target` (the pose the bucket was driven to), positive from x towards z.
    pub fn wrench(&self, world: &RockWorld, target: &Pose) -> Wrench {
        let lip = Vector2::new(target.translation.x as f64, target.translation.z as f64);
        let com = self.centre_of_mass(world);
        let com = Vector2::new(com.x as f64, com.z as f64);
        let force = Vector2::new(self.force.x as f64, self.force.z as f64);
        // In-plane moment: rotation from x towards z is about -y.
        let r = com - lip;
        Wrench { force, moment_at_lip: -self.moment.y as f64 + (r.x * force.y - r.y * force.x) }
    }

    /// The bucket's centre of mass, world frame [m].
    pub fn centre_of_mass(&self, world: &RockWorld) -> Vector {
        world.bodies[self.body].mass_properties().world_com
    }
}
