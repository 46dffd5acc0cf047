//! Realistic robot viewpoints inside a room: where a wheelchair (about 0.7 x 1.1 m) can
//! stand on free floor that it can reach from the start, clear of furniture, with the
//! pan-tilt camera (about 1.2 m up) looking into the room and tilted a little down.

use crate::world::SimWorld;
use garvey_core::ecs::RoomId;
use garvey_core::frames::Pose2;
use garvey_core::geometry::OrientedBox;
use glam::{Vec2, Vec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f32::consts::PI;

/// A robot pose and a pan-tilt setting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Viewpoint {
    /// base_link in the map.
    pub pose: Pose2,
    /// Pan, radians (positive = left).
    pub pan_rad: f32,
    /// Tilt, radians (positive = up; these look slightly down).
    pub tilt_rad: f32,
}

/// Length (along its heading) and width of the wheelchair footprint, metres.
pub const CHAIR_FOOTPRINT_M: Vec2 = Vec2::new(1.1, 0.7);
/// Clearance kept between the footprint and furniture or walls, metres.
const FOOTPRINT_CLEARANCE_M: f32 = 0.05;
/// Pan range used, radians (within the unit's limits).
const PAN_LIMIT_RAD: f32 = 1.2;

/// Up to `n` viewpoints in `room`: free, reachable floor, looking into the room. Fewer
/// come back only when the room has less free floor than that many distinct tries find
/// (an empty result for an unknown room or one with no reachable floor).
pub fn sample_viewpoints(world: &SimWorld, room: RoomId, n: usize, seed: u64) -> Vec<Viewpoint> {
    let Some(plan) = world.rooms.iter().find(|r| r.id == room) else {
        return Vec::new();
    };
    let mut rng =
        ChaCha8Rng::seed_from_u64(seed ^ (room.0 as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let map = world.floor_map(0.1);
    let reach = world.reachable_cells(&map, 0.3);
    let obstacles = floor_obstacles(world, room);
    // What the camera should look at: the room's objects' centroid, else its centre.
    let objs: Vec<Vec2> = world
        .objects
        .iter()
        .filter(|o| o.room == room && o.on.is_none())
        .map(|o| o.bbox.center.truncate())
        .collect();
    let interest = if objs.is_empty() {
        (plan.min + plan.max) * 0.5
    } else {
        objs.iter().copied().sum::<Vec2>() / objs.len() as f32
    };
    let half = CHAIR_FOOTPRINT_M * 0.5 + Vec2::splat(FOOTPRINT_CLEARANCE_M);
    let mut out = Vec::with_capacity(n);
    for _ in 0..n.saturating_mul(300).max(300) {
        if out.len() == n {
            break;
        }
        let lo = plan.min + Vec2::splat(half.y);
        let hi = plan.max - Vec2::splat(half.y);
        if hi.cmple(lo).any() {
            break;
        }
        let p = Vec2::new(
            lo.x + (hi.x - lo.x) * rng.random::<f32>(),
            lo.y + (hi.y - lo.y) * rng.random::<f32>(),
        );
        let Some((cx, cy)) = map.grid.cell_of(p) else {
            continue;
        };
        if !reach[cy * map.grid.width + cx] {
            continue;
        }
        let to_interest = (interest - p).to_angle();
        let yaw = wrap(to_interest + (rng.random::<f32>() - 0.5) * 1.6);
        let fp = OrientedBox::new(
            p.extend(0.6),
            Vec3::new(half.x * 2.0, half.y * 2.0, 1.2),
            yaw,
        );
        let corners = fp.footprint();
        if corners.iter().any(|c| !plan.contains(*c)) {
            continue;
        }
        if obstacles
            .iter()
            .any(|b| super::layouts::boxes_overlap(&fp, b, 0.0))
        {
            continue;
        }
        let pan = wrap(to_interest - yaw + (rng.random::<f32>() - 0.5) * 0.5)
            .clamp(-PAN_LIMIT_RAD, PAN_LIMIT_RAD);
        let tilt = -(0.05 + 0.3 * rng.random::<f32>());
        out.push(Viewpoint {
            pose: Pose2::new(p.x, p.y, yaw),
            pan_rad: pan,
            tilt_rad: tilt,
        });
    }
    out
}

/// Up to `n` close looks at `point` (a spot on a support surface, say): free, reachable
/// floor at `min_m..max_m` from it in `room`, the chair turned roughly towards it and the
/// pan-tilt aimed at it, off by up to `aim_jitter_rad` so the spot is not always in the
/// middle of the image. What `garvey sim export-targets` renders for the target detector.
pub fn sample_looks_at(
    world: &SimWorld,
    room: RoomId,
    point: Vec3,
    n: usize,
    (min_m, max_m): (f32, f32),
    aim_jitter_rad: f32,
    seed: u64,
) -> Vec<Viewpoint> {
    let Some(plan) = world.rooms.iter().find(|r| r.id == room) else {
        return Vec::new();
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let map = world.floor_map(0.1);
    let reach = world.reachable_cells(&map, 0.3);
    let obstacles = floor_obstacles(world, room);
    let half = CHAIR_FOOTPRINT_M * 0.5 + Vec2::splat(FOOTPRINT_CLEARANCE_M);
    let mount = garvey_core::frames::CameraMount::default().position;
    let target = point.truncate();
    let mut out = Vec::with_capacity(n);
    for _ in 0..n.saturating_mul(200).max(200) {
        if out.len() == n {
            break;
        }
        let bearing = rng.random::<f32>() * 2.0 * PI;
        let dist = min_m + (max_m - min_m) * rng.random::<f32>();
        let camera_xy = target - Vec2::from_angle(bearing) * dist;
        let yaw = wrap(bearing + (rng.random::<f32>() - 0.5) * 1.4);
        // The camera sits `mount.x` ahead of the chair's centre.
        let p = camera_xy - Vec2::from_angle(yaw) * mount.x;
        if !plan.contains(p) {
            continue;
        }
        let Some((cx, cy)) = map.grid.cell_of(p) else {
            continue;
        };
        if !reach[cy * map.grid.width + cx] {
            continue;
        }
        let fp = OrientedBox::new(
            p.extend(0.6),
            Vec3::new(half.x * 2.0, half.y * 2.0, 1.2),
            yaw,
        );
        if fp.footprint().iter().any(|c| !plan.contains(*c))
            || obstacles
                .iter()
                .any(|b| super::layouts::boxes_overlap(&fp, b, 0.0))
        {
            continue;
        }
        let to = point - (p.extend(0.0) + (Vec2::from_angle(yaw) * mount.x).extend(mount.z));
        let jitter = |rng: &mut ChaCha8Rng| (rng.random::<f32>() - 0.5) * 2.0 * aim_jitter_rad;
        let pan = wrap(to.truncate().to_angle() - yaw + jitter(&mut rng));
        if pan.abs() > PAN_LIMIT_RAD {
            continue;
        }
        let tilt = (to.z.atan2(to.truncate().length()) + jitter(&mut rng)).clamp(-1.2, 0.5);
        out.push(Viewpoint {
            pose: Pose2::new(p.x, p.y, yaw),
            pan_rad: pan,
            tilt_rad: tilt,
        });
    }
    out
}

/// What stands on the floor of `room` below the camera, and every wall: what a chair's
/// footprint must not overlap.
fn floor_obstacles(world: &SimWorld, room: RoomId) -> Vec<OrientedBox> {
    world
        .objects
        .iter()
        .filter(|o| {
            o.room == room && o.on.is_none() && o.bbox.center.z - o.bbox.half_extents.z < 1.3
        })
        .map(|o| o.bbox)
        .chain(world.walls.iter().map(|w| w.as_box()))
        .collect()
}

fn wrap(a: f32) -> f32 {
    let mut a = a % (2.0 * PI);
    if a > PI {
        a -= 2.0 * PI;
    } else if a < -PI {
        a += 2.0 * PI;
    }
    a
}
