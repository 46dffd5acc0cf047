//! Prints one episode tick by tick: pose, the request and the governed command, counted
//! collisions (with what, on the simulator) and the planner's decisions. For debugging the
//! follower and the planner:
//!
//! `cargo run -p garvey-eval --example trace_episode -- SEED [PLANNER] [EVERY_N] [WORLD] [BUILDING] [TARGET] [VIEWPOINT]`
//!
//! WORLD is `kinematic` (default) or `sim`; perception and scene are the oracles. Lines
//! `SEE` give the target's visible pixels, `PD` the belief's detection probability of the
//! surface under it; at the end, the belief and where the target really was. Instead of
//! an episode, with the world built:
//! - `TRACE_DOORS=1`: obstacle distances around each doorway;
//! - `TRACE_MAP=x,y[,yaw]`: a 3 × 2 m map of obstacle distances around (x, y), and the
//!   footprint's clearance across x at that yaw;
//! - `TRACE_ROUTE=x0,y0,yaw0,x1,y1`: the footprint route between two poses and its time;
//! - `TRACE_OBJ=i`: object i of the world.
//!
//! `TRACE_CAMERA=640x480` sets the camera (a suite's `[suite.camera]`); `TRACE_LOST=1`
//! places the target as a lost-object suite does and starts in a random room;
//! `TRACE_BUDGET=900` sets the mission's budget, seconds (default 600).
//!
//! `TRACE_SURFACES=1` also lists the known surfaces at each decision.
//!
//! `TRACE_MISSION=scenarios/X.toml` takes the world and plugins from a mission file
//! instead of the arguments (with the scene oracle for SOOR).

use garvey_core::ecs::{MissionStatus, Robot, RobotPose};
use garvey_core::mission::{BuildingKind, Mission};
use garvey_core::safety::{DriveRequest, SafeDriveCommand};
use garvey_core::taxonomy::Taxonomy;
use garvey_eval::episode::EpisodeSpec;
use garvey_search::SearchRuntime;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |i: usize, d: &str| args.get(i).cloned().unwrap_or_else(|| d.to_string());
    let seed: u64 = arg(1, "2").parse().unwrap();
    let every: usize = arg(3, "5").parse().unwrap();
    let building = if arg(5, "apartment") == "office" {
        BuildingKind::Office
    } else {
        BuildingKind::Apartment
    };
    // A lost-object suite's episode: the lost placement and a random start.
    let lost = std::env::var_os("TRACE_LOST").is_some();
    let spec = EpisodeSpec {
        building,
        seed,
        target: arg(6, "keys"),
        budget_s: std::env::var("TRACE_BUDGET")
            .map_or(600.0, |b| b.parse().expect("TRACE_BUDGET seconds")),
        planner: arg(2, "indirect"),
        perception: "oracle".into(),
        viewpoint: arg(7, "nbv"),
        scene: "oracle".into(),
        world: arg(4, "kinematic"),
        map: Default::default(),
        map_defects: None,
        placement: if lost {
            garvey_sim::generate::TargetPlacement::Lost
        } else {
            Default::default()
        },
        start: if lost {
            garvey_sim::generate::StartPlace::RandomRoom
        } else {
            Default::default()
        },
        camera: std::env::var("TRACE_CAMERA").ok().map(|wh| {
            let (w, h) = wh.split_once('x').expect("TRACE_CAMERA=WIDTHxHEIGHT");
            garvey_core::mission::CameraSection {
                width: w.parse().expect("camera width"),
                height: h.parse().expect("camera height"),
                ..Default::default()
            }
        }),
    };
    let mut registry = garvey_core::PluginRegistry::new();
    garvey_sim::register(&mut registry);
    garvey_perception::register(&mut registry);
    garvey_search::register(&mut registry);
    garvey_navigation::register(&mut registry);
    garvey_eval::register(&mut registry);
    garvey_viewpoint::register(&mut registry);
    let tax = Taxonomy::embedded();
    let m = match std::env::var("TRACE_MISSION") {
        Ok(path) => {
            // The scene oracle stands in for SOOR (this crate does not depend on it).
            let mut v: toml::Table = std::fs::read_to_string(&path).unwrap().parse().unwrap();
            let plugins = v.entry("plugins").or_insert(toml::Table::new().into());
            plugins
                .as_table_mut()
                .unwrap()
                .insert("scene".into(), "oracle".into());
            Mission::from_toml_str(&toml::to_string(&v).unwrap(), &path).unwrap()
        }
        Err(_) => Mission::from_toml_str(&spec.mission_toml(), "trace").unwrap(),
    };
    m.validate(&tax, &registry).unwrap();
    let mut app = m.build_app(tax.clone(), &registry, seed).unwrap();
    if let Ok(id) = std::env::var("TRACE_OBJ") {
        let active = app
            .world
            .resource::<garvey_core::mission::ActiveMission>()
            .clone();
        let world = garvey_eval::episode::generate_world(&active, &tax).unwrap();
        let id: usize = id.parse().unwrap();
        if let Some(o) = world.objects.get(id) {
            println!("{} {:?} on {:?}", tax.object_name(o.class), o.bbox, o.on);
        }
        return;
    }
    if let Ok(r) = std::env::var("TRACE_ROUTE") {
        app.update();
        app.update();
        let v: Vec<f32> = r.split(',').map(|t| t.parse().unwrap()).collect();
        let mut rt = app.world.resource_mut::<SearchRuntime>();
        let rt = &mut *rt;
        let goal = garvey_nav::route::RouteGoal {
            position: glam::Vec2::new(v[3], v[4]),
            tolerance_m: 0.15,
            yaw: None,
        };
        let t = std::time::Instant::now();
        let res = rt.routes.plan(
            &rt.nav,
            garvey_core::frames::Pose2::new(v[0], v[1], v[2]),
            goal,
        );
        println!("{:?} in {:.1} ms", res, t.elapsed().as_secs_f64() * 1e3);
        return;
    }
    if let Ok(at) = std::env::var("TRACE_MAP") {
        app.update();
        app.update();
        let v: Vec<f32> = at.split(',').map(|t| t.parse().unwrap()).collect();
        let rt = app.world.resource::<SearchRuntime>();
        for j in (0..40).rev() {
            let mut line = String::new();
            for i in 0..60 {
                let q = glam::Vec2::new(v[0] - 1.5 + i as f32 * 0.05, v[1] - 1.0 + j as f32 * 0.05);
                let d = rt.nav.obstacle_distance_at(q);
                line.push(if d <= 0.0 {
                    '#'
                } else if d < 0.4 {
                    '+'
                } else if d < 0.72 {
                    '.'
                } else {
                    ' '
                });
            }
            println!("{line}");
        }
        if v.len() >= 3 {
            for i in -6..=6 {
                let q = glam::Vec2::new(v[0] + i as f32 * 0.025, v[1]);
                let c = garvey_nav::footprint_guard::footprint_clearance_m(
                    &rt.nav,
                    garvey_core::frames::Pose2::new(q.x, q.y, v[2]),
                    1.1,
                    0.7,
                );
                println!(
                    "x {:.3} clearance {c:.3} centre {:.3}",
                    q.x,
                    rt.nav.obstacle_distance_at(q)
                );
            }
        }
        return;
    }
    if std::env::var("TRACE_DOORS").is_ok() {
        app.update();
        app.update();
        let map = app.world.resource::<garvey_core::ecs::FloorMap>().clone();
        let rt = app.world.resource::<SearchRuntime>();
        for d in &map.rooms.doorways {
            let c = d.center;
            let f = |dx: f32, dy: f32| rt.nav.obstacle_distance_at(c + glam::Vec2::new(dx, dy));
            println!(
                "door {:?} w {} +x {:.2} -x {:.2} +y {:.2} -y {:.2} | 0.8: +y {:.2} -y {:.2}",
                c,
                d.width_m,
                f(0.6, 0.0),
                f(-0.6, 0.0),
                f(0.0, 0.6),
                f(0.0, -0.6),
                f(0.0, 0.8),
                f(0.0, -0.8)
            );
        }
        return;
    }
    let target_xy = {
        let active = app
            .world
            .resource::<garvey_core::mission::ActiveMission>()
            .clone();
        let world = garvey_eval::episode::generate_world(&active, &tax).unwrap();
        let tc = tax.object_id(&spec.target).unwrap();
        world
            .objects
            .iter()
            .find(|o| o.class == tc)
            .map(|o| glam::Vec2::new(o.bbox.center.x, o.bbox.center.y))
    };
    let mut last_pd = 0.0f32;
    let mut decisions = 0;
    let mut events = 0;
    let mut collisions = 0;
    let t0 = std::time::Instant::now();
    for tick in 0.. {
        app.update();
        let pose = {
            let mut q = app
                .world
                .query_filtered::<&RobotPose, bevy_ecs::prelude::With<Robot>>();
            q.iter(&app.world).next().map(|p| p.0)
        };
        let req = app.world.get_resource::<DriveRequest>().copied();
        let cmd = app.world.get_resource::<SafeDriveCommand>().copied();
        let status = app.world.resource::<MissionStatus>().clone();
        if let Some(rt) = app.world.get_resource::<SearchRuntime>() {
            if rt.stalled_since_s.is_some()
                && tick % every == 0
                && let Some(p) = pose
            {
                use garvey_nav::follower::Twist;
                use garvey_nav::footprint_guard::*;
                let cfg = GuardConfig::default();
                let lim = RolloutLimits::default();
                let here = footprint_clearance_m(&rt.nav, p, 1.1, 0.7);
                let mut line = format!("        STALL here {here:.3}");
                for (v, w) in [(-0.2, 0.0), (0.2, 0.0), (0.0, 0.5), (0.0, -0.5)] {
                    let t = Twist {
                        linear_mps: v,
                        angular_rps: w,
                    };
                    let c = rollout_clearance_m(&rt.nav, &cfg, &lim, p, Twist::default(), t);
                    line += &format!(" ({v},{w})->{c:.3}");
                }
                println!("{line}");
            }
            if let (Some(t), Some(p)) = (target_xy, pose) {
                let best = rt
                    .belief
                    .surfaces
                    .values()
                    .filter(|h| {
                        glam::Vec2::new(h.bbox.center.x, h.bbox.center.y).distance(t) < 0.25
                    })
                    .map(|h| h.best_pd)
                    .fold(0.0f32, f32::max);
                if best > last_pd + 0.05
                    && let Some(f) = app
                        .world
                        .resource::<garvey_core::ecs::LatestFrame>()
                        .0
                        .as_ref()
                {
                    let cam = garvey_core::detection_model::CameraView {
                        intrinsics: f.intrinsics,
                        map_from_optical: f.frames.map_from_optical(),
                    };
                    for h in rt.belief.surfaces.values().filter(|h| {
                        glam::Vec2::new(h.bbox.center.x, h.bbox.center.y).distance(t) < 0.25
                    }) {
                        let c = cam.position();
                        let pts = h.top_points();
                        let q = pts[4];
                        let d = (c - q).length();
                        let cos = (c - q).normalize().z;
                        println!(
                            "        cam ({:.2},{:.2},{:.2}) top ({:.2},{:.2},{:.2}) d {d:.2} cos {cos:.2} f {:.0} px {:.1} pd {:.2} box {:?}",
                            c.x,
                            c.y,
                            c.z,
                            q.x,
                            q.y,
                            q.z,
                            f.intrinsics.fy,
                            f.intrinsics.fy
                                * f.intrinsics.fy
                                * rt.config.detection.target_area_m2
                                * cos
                                / (d * d),
                            h.detection_probability(&cam, Some(&f.depth_m), &rt.config.detection),
                            h.bbox.half_extents
                        );
                    }
                    println!(
                        "{:7.1} PD target surface best_pd {last_pd:.2} -> {best:.2} from ({:.2},{:.2},{:.2})",
                        app.time_s(),
                        p.x,
                        p.y,
                        p.yaw
                    );
                    last_pd = best;
                }
            }
            while decisions < rt.decisions.len() {
                let (t, d) = &rt.decisions[decisions];
                println!("{t:7.1} DECIDE {d} [evidence {:.4}]", rt.snapshot.evidence);
                if std::env::var("TRACE_SURFACES").is_ok() {
                    for (id, sf) in &rt.belief.surfaces {
                        println!(
                            "        surface {} room {} at ({:.2},{:.2}) best_pd {:.3} P {:.4} inspections {:?}",
                            id.0,
                            sf.room.0,
                            sf.bbox.center.x,
                            sf.bbox.center.y,
                            sf.best_pd,
                            rt.snapshot.surfaces.get(id).copied().unwrap_or(0.0),
                            rt.inspections.get(id)
                        );
                    }
                }
                if let Some(a) = &rt.current {
                    let path: Vec<String> = a
                        .route
                        .points()
                        .iter()
                        .map(|q| format!("({:.2},{:.2})", q.x, q.y))
                        .collect();
                    println!("        path {} legs {:?}", path.join(" "), a.route.legs);
                }
                decisions += 1;
            }
        }
        if let (Some(t), Some(p)) = (
            app.world.get_resource::<garvey_core::ecs::WorldTruth>(),
            pose,
        ) && let Some(latest) = t.latest.as_ref()
        {
            let tc = tax.object_id(&spec.target).unwrap();
            let camera = app
                .world
                .resource::<garvey_core::ecs::LatestFrame>()
                .0
                .as_ref()
                .map(|f| {
                    f.frames
                        .map_from_optical()
                        .transform_point(glam::Vec3::ZERO)
                });
            for o in latest.objects.iter().filter(|o| o.class == tc) {
                let c = o.box_map.center;
                // Distance from the camera and cos of the angle to the vertical (the
                // detection model's incidence on a horizontal surface).
                let (d, cos) = camera.map_or((f32::NAN, f32::NAN), |e| {
                    let v = e - c;
                    (v.length(), v.z / v.length().max(1e-6))
                });
                println!(
                    "{:7.1} SEE target px {} vis {:.2} from ({:.2},{:.2}) horiz {:.2} m depth {d:.2} m cos {cos:.3}",
                    app.time_s(),
                    o.pixels,
                    o.visibility,
                    p.x,
                    p.y,
                    glam::Vec2::new(c.x - p.x, c.y - p.y).length()
                );
            }
        }
        if let Some(state) = app.world.get_resource::<garvey_sim::plugin::SimState>() {
            let ev = state.physics.collision_events();
            while events < ev.len() {
                println!("{:7.2} HIT {:?}", ev[events].time_s, ev[events].object);
                events += 1;
            }
        }
        if status.collisions != collisions {
            collisions = status.collisions;
            println!("{:7.1} COLLISION #{collisions}", app.time_s());
        }
        if tick % every == 0
            && let (Some(p), Some(r), Some(c)) = (pose, req, cmd)
        {
            println!(
                "{:7.1} pose ({:6.2},{:6.2},{:5.2}) req ({:5.2},{:5.2}) cmd ({:5.2},{:5.2})",
                app.time_s(),
                p.x,
                p.y,
                p.yaw,
                r.linear_mps,
                r.angular_rps,
                c.linear_mps(),
                c.angular_rps()
            );
        }
        if status.outcome.is_some() || app.time_s() > spec.budget_s + 1.0 {
            if let Some(rt) = app.world.get_resource::<SearchRuntime>() {
                println!(
                    "looks {:?} unreachable {:?}",
                    rt.looks, rt.unreachable_rooms
                );
                println!("inspections {:?}", rt.inspections);
                println!("P(room) {:?}", rt.snapshot.rooms);
                println!("P(elsewhere) {:?}", rt.snapshot.elsewhere);
                for (id, h) in &rt.belief.surfaces {
                    println!(
                        "surface {} {} room {} at ({:.2},{:.2}) best_pd {:.3} P {:.4}",
                        id.0,
                        tax.object_name(h.class),
                        h.room.0,
                        h.bbox.center.x,
                        h.bbox.center.y,
                        h.best_pd,
                        rt.snapshot.surfaces.get(id).copied().unwrap_or(0.0)
                    );
                }
                let end = {
                    let mut q = app
                        .world
                        .query_filtered::<&RobotPose, bevy_ecs::prelude::With<Robot>>();
                    q.iter(&app.world).next().map(|p| p.0)
                };
                let map = app.world.resource::<garvey_core::ecs::FloorMap>();
                let active = app
                    .world
                    .resource::<garvey_core::mission::ActiveMission>()
                    .clone();
                if let Ok(world) = garvey_eval::episode::generate_world(&active, &tax) {
                    let tc = tax.object_id(&spec.target).unwrap();
                    for o in world.objects.iter().filter(|o| o.class == tc) {
                        let c = glam::Vec2::new(o.bbox.center.x, o.bbox.center.y);
                        let room = map.rooms.rooms.iter().find(|r| r.contains(c)).map(|r| r.id);
                        let on =
                            o.on.map(|s| tax.object_name(world.object(s).class).to_string());
                        println!(
                            "TARGET at ({:.2}, {:.2}, {:.2}) in room {room:?} on {on:?}",
                            c.x, c.y, o.bbox.center.z
                        );
                        // Viewpoint routes on the floor map: from the start (episode
                        // validity) and from where the chair ended.
                        let cfg = garvey_search::SearchConfig::default();
                        let prof = garvey_core::ecs::NavProfile::default();
                        let s0 = world.start;
                        let walls = |a, b| world.wall_between(a, b);
                        let from_start = garvey_eval::episode::target_viewpoint_route_m(
                            map,
                            s0,
                            &[c],
                            &cfg,
                            &prof,
                            &walls,
                        );
                        let from_end = end.and_then(|e| {
                            garvey_eval::episode::target_viewpoint_route_m(
                                map,
                                e,
                                &[c],
                                &cfg,
                                &prof,
                                &walls,
                            )
                        });
                        println!(
                            "VIEWPOINT route from the start {from_start:?} m, from the end pose {end:?} {from_end:?} m"
                        );
                    }
                }
            }
            println!(
                "END {:?} collisions {} at {:.1} s, wall {:.1} s",
                status.outcome,
                status.collisions,
                app.time_s(),
                t0.elapsed().as_secs_f64()
            );
            break;
        }
    }
}
