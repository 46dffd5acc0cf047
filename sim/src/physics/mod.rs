//! The Rapier world of a [`SimWorld`]: static colliders for walls and furniture, and the
//! wheelchair as a dynamic rigid body driven by its motor model, with contacts counted as
//! collisions. Stepping is fixed-step and single-threaded, so the same commands give the
//! same trajectory bit for bit.
//!
//! The chair is a planar body (z translation and roll/pitch locked, no gravity): each step
//! its velocity is set from the motors and Rapier's contact solver keeps it out of walls
//! and furniture. Things lying on surfaces (targets, clutter) get no colliders: the chair
//! cannot reach them.

mod pan_tilt;
mod wheelchair;

pub use pan_tilt::PanTiltUnit;
pub use wheelchair::{DriveMotors, WheelchairConfig};

use crate::world::{PartShape, SimObjectId, SimWorld};
use garvey_core::ecs::BaseVelocity;
use garvey_core::frames::Pose2;
use glam::{Quat, Vec3};
use rapier3d::prelude::*;

/// A contact that counted as a collision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollisionEvent {
    /// Simulated time since the start, seconds.
    pub time_s: f64,
    /// What was hit: an object, or `None` for a wall.
    pub object: Option<SimObjectId>,
}

/// A contact with the same collider counts again only after this long without touching it,
/// so scraping along a wall is one collision, not one per step.
const COLLISION_DEBOUNCE_S: f64 = 0.5;

/// User data on static colliders: 0 = wall, else object id + 1.
fn user_data_of(object: Option<SimObjectId>) -> u128 {
    object.map_or(0, |o| o.0 as u128 + 1)
}

/// The physics of one building with one wheelchair in it.
pub struct SimPhysics {
    world: PhysicsWorld,
    chair: RigidBodyHandle,
    chair_collider: ColliderHandle,
    config: WheelchairConfig,
    motors: DriveMotors,
    time_s: f64,
    /// Per static collider (by slot index): when it last touched the chair.
    last_touch_s: Vec<Option<f64>>,
    collisions: Vec<CollisionEvent>,
    distance_m: f64,
}

impl SimPhysics {
    /// Builds the colliders of `world` and puts the chair at `world.start`.
    pub fn new(world: &SimWorld, config: &WheelchairConfig) -> Self {
        let mut pw = PhysicsWorld::new();
        pw.gravity = Vector::ZERO;
        for wall in &world.walls {
            let b = wall.as_box();
            pw.colliders.insert(
                ColliderBuilder::cuboid(b.half_extents.x, b.half_extents.y, b.half_extents.z)
                    .position(Pose::from_parts(b.center, Quat::from_rotation_z(b.yaw)))
                    .user_data(user_data_of(None))
                    .friction(0.3),
            );
        }
        for o in world.objects.iter().filter(|o| o.on.is_none()) {
            for part in &o.parts {
                let builder = match part.shape {
                    PartShape::Cuboid { half_extents: h } => ColliderBuilder::cuboid(h.x, h.y, h.z)
                        .position(Pose::from_parts(part.pose.translation, part.pose.rotation)),
                    // Parry's cylinders stand along y; ours along z.
                    PartShape::Cylinder {
                        radius,
                        half_height,
                    } => ColliderBuilder::cylinder(half_height, radius).position(Pose::from_parts(
                        part.pose.translation,
                        part.pose.rotation * Quat::from_rotation_x(std::f32::consts::FRAC_PI_2),
                    )),
                };
                pw.colliders
                    .insert(builder.user_data(user_data_of(Some(o.id))).friction(0.3));
            }
        }
        let start = world.start;
        let chair = pw.bodies.insert(
            RigidBodyBuilder::dynamic()
                .pose(Pose::from_parts(
                    Vec3::new(start.x, start.y, 0.0),
                    Quat::from_rotation_z(start.yaw),
                ))
                .locked_axes(
                    LockedAxes::TRANSLATION_LOCKED_Z
                        | LockedAxes::ROTATION_LOCKED_X
                        | LockedAxes::ROTATION_LOCKED_Y,
                )
                .ccd_enabled(true)
                .can_sleep(false),
        );
        let half_h = 0.5 * (config.height_m - config.clearance_m);
        let chair_collider = pw.colliders.insert_with_parent(
            ColliderBuilder::cuboid(0.5 * config.length_m, 0.5 * config.width_m, half_h)
                .translation(Vec3::new(0.0, 0.0, config.clearance_m + half_h))
                .mass(config.mass_kg)
                .friction(0.3),
            chair,
            &mut pw.bodies,
        );
        let slots = pw
            .colliders
            .iter()
            .map(|(h, _)| h.0.into_raw_parts().0 as usize)
            .max();
        Self {
            world: pw,
            chair,
            chair_collider,
            config: *config,
            motors: DriveMotors::default(),
            time_s: 0.0,
            last_touch_s: vec![None; slots.map_or(0, |s| s + 1)],
            collisions: Vec::new(),
            distance_m: 0.0,
        }
    }

    /// The chair's configuration.
    pub fn config(&self) -> &WheelchairConfig {
        &self.config
    }

    /// Advances by `dt_s` with the motors driven towards `linear_mps` / `angular_rps`.
    pub fn step(&mut self, dt_s: f32, linear_mps: f32, angular_rps: f32) {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return;
        }
        self.motors
            .drive(&self.config, linear_mps, angular_rps, dt_s);
        let (v, w) = self.motors.body_velocity(&self.config);
        let before = self.pose();
        {
            let body = &mut self.world.bodies[self.chair];
            let heading = body.rotation() * Vec3::X;
            body.set_linvel(Vec3::new(heading.x, heading.y, 0.0) * v, true);
            body.set_angvel(Vec3::new(0.0, 0.0, w), true);
        }
        self.world.integration_parameters.dt = dt_s;
        self.world.step();
        self.time_s += dt_s as f64;
        let after = self.pose();
        self.distance_m += ((after.x - before.x).hypot(after.y - before.y)) as f64;
        self.count_contacts();
    }

    fn count_contacts(&mut self) {
        let now = self.time_s;
        let me = self.chair_collider;
        let touching: Vec<ColliderHandle> = self
            .world
            .narrow_phase
            .contact_pairs_with(me)
            .filter(|p| p.has_any_active_contact())
            .map(|p| {
                if p.collider1 == me {
                    p.collider2
                } else {
                    p.collider1
                }
            })
            .collect();
        for other in touching {
            let slot = other.0.into_raw_parts().0 as usize;
            if slot >= self.last_touch_s.len() {
                self.last_touch_s.resize(slot + 1, None);
            }
            let fresh = self.last_touch_s[slot].is_none_or(|t| now - t > COLLISION_DEBOUNCE_S);
            if fresh {
                let data = self.world.colliders[other].user_data;
                self.collisions.push(CollisionEvent {
                    time_s: now,
                    object: (data > 0).then(|| SimObjectId((data - 1) as u32)),
                });
            }
            self.last_touch_s[slot] = Some(now);
        }
    }

    /// Pose of base_link in the map.
    pub fn pose(&self) -> Pose2 {
        let body = &self.world.bodies[self.chair];
        let t = body.translation();
        let x = body.rotation() * Vec3::X;
        Pose2::new(t.x, t.y, x.y.atan2(x.x))
    }

    /// Measured velocity of the body (after contacts): forward speed and turn rate.
    pub fn velocity(&self) -> BaseVelocity {
        let body = &self.world.bodies[self.chair];
        let heading = body.rotation() * Vec3::X;
        BaseVelocity {
            linear_mps: body.linvel().dot(heading),
            angular_rps: body.angvel().z,
        }
    }

    /// The motors' state.
    pub fn motors(&self) -> DriveMotors {
        self.motors
    }

    /// Collisions counted so far.
    pub fn collisions(&self) -> u32 {
        self.collisions.len() as u32
    }

    /// Every counted collision, oldest first.
    pub fn collision_events(&self) -> &[CollisionEvent] {
        &self.collisions
    }

    /// Whether the chair touches anything right now.
    pub fn in_contact(&self) -> bool {
        self.world
            .narrow_phase
            .contact_pairs_with(self.chair_collider)
            .any(|p| p.has_any_active_contact())
    }

    /// Distance driven (path length of base_link), metres.
    pub fn distance_m(&self) -> f64 {
        self.distance_m
    }

    /// Simulated time so far, seconds.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Number of static colliders (walls and furniture parts).
    pub fn static_collider_count(&self) -> usize {
        self.world.colliders.len() - 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{furnished_room, walled_room};
    use glam::Vec2;

    #[test]
    fn drives_straight_within_limits() {
        let w = walled_room(Vec2::new(20.0, 6.0));
        let cfg = WheelchairConfig::default();
        let mut sim = SimPhysics::new(
            &{
                let mut w = w;
                w.start = Pose2::new(2.0, 3.0, 0.0);
                w
            },
            &cfg,
        );
        let dt = 1.0 / 60.0;
        let mut prev = 0.0;
        for _ in 0..300 {
            sim.step(dt, 10.0, 0.0);
            let v = sim.velocity().linear_mps;
            assert!(v <= cfg.max_linear_mps + 1e-3, "{v}");
            assert!(
                v - prev <= cfg.max_wheel_accel_mps2 * dt + 1e-3,
                "{prev} -> {v}"
            );
            prev = v;
        }
        let p = sim.pose();
        // 5 s: ramp 1.33 s to 1.6 m/s, then cruise.
        let expected = 2.0 + 0.5 * 1.6 * (1.6 / 1.2) + 1.6 * (5.0 - 1.6 / 1.2);
        assert!((p.x - expected).abs() < 0.05, "{p:?} vs {expected}");
        assert!((p.y - 3.0).abs() < 1e-3 && p.yaw.abs() < 1e-3);
        assert_eq!(sim.collisions(), 0);
        assert!((sim.distance_m() - (p.x - 2.0) as f64).abs() < 1e-3);
    }

    #[test]
    fn cannot_pass_through_walls() {
        let w = walled_room(Vec2::new(6.0, 5.0));
        let mut sim = SimPhysics::new(&w, &WheelchairConfig::default());
        // Full speed at the east wall (inner face x = 5.95) for 10 s.
        for _ in 0..600 {
            sim.step(1.0 / 60.0, 5.0, 0.0);
        }
        let p = sim.pose();
        let half_len = 0.55;
        assert!(p.x + half_len <= 5.95 + 0.02, "{p:?}");
        assert!(p.x > 5.0, "it drove up to the wall: {p:?}");
        assert_eq!(sim.collisions(), 1, "{:?}", sim.collision_events());
        assert_eq!(sim.collision_events()[0].object, None);
        assert!(sim.velocity().linear_mps.abs() < 0.05);
        // Turning into a corner and pushing still keeps it inside.
        for _ in 0..600 {
            sim.step(1.0 / 60.0, 1.0, 0.6);
        }
        let p = sim.pose();
        let corners = garvey_core::geometry::OrientedBox::new(
            Vec3::new(p.x, p.y, 0.5),
            Vec3::new(1.1, 0.7, 1.0),
            p.yaw,
        )
        .footprint();
        for c in corners {
            assert!(
                c.x > 0.03 && c.x < 5.97 && c.y > 0.03 && c.y < 4.97,
                "{c:?} of {p:?}"
            );
        }
    }

    #[test]
    fn bumps_into_furniture_without_entering_it() {
        let w = furnished_room();
        let cfg = WheelchairConfig::default();
        let mut sim = SimPhysics::new(&w, &cfg);
        assert!(sim.static_collider_count() > 60);
        let standing: Vec<_> = w.objects.iter().filter(|o| o.on.is_none()).collect();
        // From (2, 3.2) east into the chair at the dining table's west end, then on.
        for _ in 0..400 {
            sim.step(1.0 / 60.0, 0.8, 0.0);
            let p = sim.pose();
            let body = garvey_core::geometry::OrientedBox::new(
                Vec3::new(p.x, p.y, 0.05 + 0.625),
                Vec3::new(cfg.length_m, cfg.width_m, 1.25),
                p.yaw,
            );
            for o in &standing {
                // The amodal boxes of chairs and tables are solid enough to the base:
                // at most a centimetre of contact depth over a face.
                let overlap = body.intersection_volume(&o.bbox);
                assert!(
                    overlap < 0.004,
                    "{overlap} m³ inside object {:?} at {p:?}",
                    o.id
                );
            }
        }
        assert!(sim.collisions() >= 1);
        assert!(sim.collision_events()[0].object.is_some());
        assert!(sim.pose().x < 3.5, "{:?}", sim.pose());
    }

    #[test]
    fn same_commands_same_trajectory() {
        let w = furnished_room();
        let run = || {
            let mut sim = SimPhysics::new(&w, &WheelchairConfig::default());
            let mut trace = Vec::new();
            for i in 0..900 {
                let t = i as f32 / 60.0;
                sim.step(
                    1.0 / 60.0,
                    0.9 * (t * 0.7).sin().abs(),
                    0.8 * (t * 0.31).cos(),
                );
                trace.push(sim.pose());
            }
            (trace, sim.collisions())
        };
        let (a, ca) = run();
        let (b, cb) = run();
        assert_eq!(ca, cb);
        assert!(a.iter().zip(&b).all(|(p, q)| p.x.to_bits() == q.x.to_bits()
            && p.y.to_bits() == q.y.to_bits()
            && p.yaw.to_bits() == q.yaw.to_bits()));
    }
}
