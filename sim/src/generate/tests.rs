//! Properties of generated buildings: determinism, room counts, scene coverage, no
//! interpenetration, everything inside its room, a clear way to every room, targets,
//! the group overlap the scene classifier relies on, and the bad-input errors.

use super::layouts::boxes_overlap;
use super::*;
use std::collections::BTreeMap;

fn tax() -> Taxonomy {
    Taxonomy::embedded()
}

fn worlds(kind: BuildingKind, seeds: std::ops::Range<u64>) -> Vec<SimWorld> {
    let t = tax();
    seeds
        .map(|s| {
            generate(&BuildingSpec::new(kind, s), &t)
                .unwrap_or_else(|e| panic!("{kind:?} seed {s}: {e}"))
        })
        .collect()
}

#[test]
fn same_seed_same_world() {
    let t = tax();
    for kind in [BuildingKind::Apartment, BuildingKind::Office] {
        let a = generate(&BuildingSpec::new(kind, 42), &t).unwrap();
        let b = generate(&BuildingSpec::new(kind, 42), &t).unwrap();
        assert_eq!(a, b);
        let c = generate(&BuildingSpec::new(kind, 43), &t).unwrap();
        assert_ne!(a, c);
    }
    let r1 = generate_room(t.scene_id("kitchen").unwrap(), 5, &t);
    let r2 = generate_room(t.scene_id("kitchen").unwrap(), 5, &t);
    assert_eq!(r1, r2);
}

#[test]
fn room_counts_stay_in_range_and_every_class_occurs() {
    let t = tax();
    let mut seen = std::collections::BTreeSet::new();
    for (kind, lo, hi) in [
        (BuildingKind::Apartment, 4, 8),
        (BuildingKind::Office, 6, 12),
    ] {
        let mut counts = std::collections::BTreeSet::new();
        for w in worlds(kind, 0..24) {
            assert!(
                (lo..=hi).contains(&w.rooms.len()),
                "{kind:?}: {} rooms",
                w.rooms.len()
            );
            counts.insert(w.rooms.len());
            for r in &w.rooms {
                seen.insert(t.scene_name(r.scene).to_string());
            }
        }
        assert!(
            counts.len() >= 3,
            "{kind:?} room counts do not vary: {counts:?}"
        );
        let spec = BuildingSpec {
            rooms: Some(hi as u32),
            ..BuildingSpec::new(kind, 9)
        };
        assert_eq!(generate(&spec, &t).unwrap().rooms.len(), hi);
    }
    let missing: Vec<&String> = t.scenes().iter().filter(|s| !seen.contains(*s)).collect();
    assert!(missing.is_empty(), "never generated: {missing:?}");
}

#[test]
fn forced_scenes_appear() {
    let t = tax();
    let scenes = scenes_by_name(&["lecture_theatre", "library", "bedroom"], &t).unwrap();
    for seed in 0..3 {
        let spec = BuildingSpec {
            scenes: scenes.clone(),
            ..BuildingSpec::new(BuildingKind::Office, seed)
        };
        let w = generate(&spec, &t).unwrap();
        for s in &scenes {
            assert!(
                w.rooms.iter().any(|r| r.scene == *s),
                "seed {seed}: {} missing",
                t.scene_name(*s)
            );
        }
    }
}

/// No two objects interpenetrate (except a thing and what it lies on, whose box may hold
/// it, as a bed's holds a phone on the mattress), and every object is inside its room.
fn check_no_overlaps(w: &SimWorld, t: &Taxonomy) {
    for (i, a) in w.objects.iter().enumerate() {
        let room = &w.rooms[a.room.0 as usize];
        for c in a.bbox.footprint() {
            assert!(
                c.x >= room.min.x - 1e-3
                    && c.y >= room.min.y - 1e-3
                    && c.x <= room.max.x + 1e-3
                    && c.y <= room.max.y + 1e-3,
                "seed {}: {} outside room {}",
                w.seed,
                t.object_name(a.class),
                room.id.0
            );
        }
        for b in &w.objects[i + 1..] {
            let related = a.on == Some(b.id) || b.on == Some(a.id);
            if related {
                continue;
            }
            assert!(
                !boxes_overlap(&a.bbox, &b.bbox, 2e-3),
                "seed {}: {} #{} overlaps {} #{}",
                w.seed,
                t.object_name(a.class),
                a.id.0,
                t.object_name(b.class),
                b.id.0
            );
        }
    }
}

#[test]
fn furniture_does_not_interpenetrate_and_stays_in_its_room() {
    let t = tax();
    for kind in [BuildingKind::Apartment, BuildingKind::Office] {
        for w in worlds(kind, 0..6) {
            check_no_overlaps(&w, &t);
        }
    }
    for s in 0..t.num_scenes() as u16 {
        let w = generate_room(SceneClassId(s), 11, &t);
        check_no_overlaps(&w, &t);
    }
}

#[test]
fn a_wheelchair_can_reach_every_room_and_doorway() {
    for kind in [BuildingKind::Apartment, BuildingKind::Office] {
        for w in worlds(kind, 0..6) {
            let map = w.floor_map(0.05);
            let reach = w.reachable_cells(&map, 0.3);
            let g = &map.grid;
            for d in &w.doorways {
                let (x, y) = g.cell_of(d.center).unwrap();
                assert!(
                    reach[y * g.width + x],
                    "seed {}: doorway {:?} unreachable",
                    w.seed,
                    d.center
                );
            }
            for r in &w.rooms {
                let n = (0..g.height)
                    .flat_map(|y| (0..g.width).map(move |x| (x, y)))
                    .filter(|&(x, y)| reach[y * g.width + x] && r.contains(g.center_of(x, y)))
                    .count();
                assert!(
                    n as f32 * 0.05 * 0.05 > 0.5,
                    "seed {}: room {} has {n} reachable cells",
                    w.seed,
                    r.id.0
                );
            }
        }
    }
}

#[test]
fn every_target_class_once_on_a_support() {
    let t = tax();
    let targets: Vec<_> = t
        .objects_of_kind(garvey_core::taxonomy::ObjectKind::Target)
        .collect();
    for kind in [BuildingKind::Apartment, BuildingKind::Office] {
        for w in worlds(kind, 0..6) {
            for &c in &targets {
                let found: Vec<_> = w.objects.iter().filter(|o| o.class == c).collect();
                assert_eq!(
                    found.len(),
                    1,
                    "seed {}: {} x{}",
                    w.seed,
                    t.object_name(c),
                    found.len()
                );
                let support = w.object(found[0].on.expect("a target lies on something"));
                assert!(
                    support.support_top_m.is_some() || t.object(support.class).support,
                    "{}",
                    t.object_name(support.class)
                );
            }
        }
    }
    // Keys mostly end up in the key dish by an apartment's entrance.
    let keys = t.object_id("keys").unwrap();
    let dish = t.object_id("key_dish").unwrap();
    let apartments = worlds(BuildingKind::Apartment, 0..12);
    let with_dish = apartments
        .iter()
        .filter(|w| w.objects.iter().any(|o| o.class == dish))
        .count();
    let in_dish = apartments
        .iter()
        .filter(|w| {
            w.objects
                .iter()
                .any(|o| o.class == keys && o.on.is_some_and(|s| w.object(s).class == dish))
        })
        .count();
    assert!(
        with_dish >= 10,
        "a key dish by the entrance in only {with_dish}/12 apartments"
    );
    assert!(
        in_dish * 2 >= with_dish,
        "keys in the dish in {in_dish} of {with_dish} apartments with one"
    );
}

/// Mean normalised histogram of furniture-and-appliance classes over rooms of a class.
fn class_histogram(scene: &str, n: u64, t: &Taxonomy) -> BTreeMap<String, f32> {
    let id = t.scene_id(scene).unwrap();
    let mut sum = BTreeMap::new();
    for seed in 0..n {
        let w = generate_room(id, 1000 + seed, t);
        let kept: Vec<_> = w
            .objects
            .iter()
            .filter(|o| {
                matches!(
                    t.object(o.class).kind,
                    garvey_core::taxonomy::ObjectKind::Furniture
                        | garvey_core::taxonomy::ObjectKind::Appliance
                )
            })
            .collect();
        for o in &kept {
            *sum.entry(t.object_name(o.class).to_string()).or_insert(0.0) +=
                1.0 / kept.len() as f32 / n as f32;
        }
    }
    sum
}

fn total_variation(a: &BTreeMap<String, f32>, b: &BTreeMap<String, f32>) -> f32 {
    let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    keys.iter()
        .map(|k| (a.get(*k).unwrap_or(&0.0) - b.get(*k).unwrap_or(&0.0)).abs())
        .sum::<f32>()
        * 0.5
}

#[test]
fn the_two_groups_share_classes_and_counts_but_not_arrangements() {
    let t = tax();
    let groups = [
        vec![
            "conference_room",
            "classroom",
            "dining_area",
            "discussion_area",
            "lecture_theatre",
        ],
        vec![
            "office",
            "home_office",
            "computer_room",
            "study_space",
            "library",
        ],
    ];
    let hists: Vec<Vec<BTreeMap<String, f32>>> = groups
        .iter()
        .map(|g| g.iter().map(|s| class_histogram(s, 12, &t)).collect())
        .collect();
    let mut report = String::new();
    let mut worst_within = 0.0f32;
    for (g, group) in groups.iter().enumerate() {
        for i in 0..group.len() {
            for j in i + 1..group.len() {
                let tv = total_variation(&hists[g][i], &hists[g][j]);
                report += &format!("{} vs {}: {tv:.2}\n", group[i], group[j]);
                worst_within = worst_within.max(tv);
            }
        }
    }
    let mut best_across = 1.0f32;
    for i in 0..5 {
        for j in 0..5 {
            best_across = best_across.min(total_variation(&hists[0][i], &hists[1][j]));
        }
    }
    for other in ["bedroom", "kitchen", "bathroom", "living_room"] {
        let h = class_histogram(other, 6, &t);
        for g in &hists {
            for x in g {
                best_across = best_across.min(total_variation(&h, x));
            }
        }
    }
    report +=
        &format!("worst within a group {worst_within:.2}, best across groups {best_across:.2}");
    println!("{report}");
    // Measured on 12 rooms per class: within-group total variation at most 0.40,
    // across groups (and against bedroom, kitchen, bathroom, living room) at least 0.72.
    assert!(worst_within < 0.5, "{report}");
    assert!(best_across > worst_within + 0.15, "{report}");
}

#[test]
fn a_room_too_small_fails_after_bounded_retries_with_a_clear_error() {
    let t = tax();
    let err = try_generate_room(
        t.scene_id("lecture_theatre").unwrap(),
        1,
        Some(Vec2::new(2.0, 2.0)),
        &t,
    )
    .unwrap_err();
    let msg = err.to_string();
    assert!(
        matches!(err, GenerateError::ImpossibleLayout { attempts: 8, .. }),
        "{msg}"
    );
    assert!(
        msg.contains("lecture_theatre") && msg.contains("8 attempts") && msg.contains("2.0 x 2.0"),
        "{msg}"
    );
}

#[test]
fn bad_input_is_refused_with_names() {
    let t = tax();
    let err = scenes_by_name(&["kitchen", "kichen"], &t)
        .unwrap_err()
        .to_string();
    assert!(err.contains("kichen") && err.contains("kitchen"), "{err}");
    let spec = BuildingSpec {
        rooms: Some(3),
        ..BuildingSpec::new(BuildingKind::Apartment, 0)
    };
    let err = generate(&spec, &t).unwrap_err().to_string();
    assert!(err.contains("4–8"), "{err}");
    let many = scenes_by_name(&["bedroom", "kitchen", "bathroom", "library", "lab"], &t).unwrap();
    let spec = BuildingSpec {
        rooms: Some(4),
        scenes: many,
        ..BuildingSpec::new(BuildingKind::Apartment, 0)
    };
    assert!(matches!(
        generate(&spec, &t),
        Err(GenerateError::TooManyScenes { .. })
    ));
    let spec = BuildingSpec {
        scenes: vec![SceneClassId(999)],
        ..BuildingSpec::new(BuildingKind::Office, 0)
    };
    assert!(generate(&spec, &t).unwrap_err().to_string().contains("999"));
    let nan =
        try_generate_room(SceneClassId(0), 0, Some(Vec2::new(f32::NAN, 3.0)), &t).unwrap_err();
    assert!(matches!(nan, GenerateError::NotFinite(_)), "{nan}");
    let mut w = generate_room(SceneClassId(0), 0, &t);
    assert!(w.validate(&t).is_ok());
    w.start.yaw = f32::NAN;
    assert!(w.validate(&t).unwrap_err().contains("start pose"));
    // Unknown classes in a world description.
    let mut w = generate_room(SceneClassId(0), 0, &t);
    w.objects[0].class = garvey_core::taxonomy::ObjectClassId(999);
    w.objects[0].bbox.yaw = f32::NAN;
    assert!(w.validate(&t).unwrap_err().contains("class id 999"));
    let mut w = generate_room(SceneClassId(0), 0, &t);
    w.rooms[0].scene = SceneClassId(500);
    assert!(w.validate(&t).unwrap_err().contains("scene class id 500"));
    // world.target_scene with a class that is not a target.
    let spec = BuildingSpec {
        target_scene: Some(TargetScene {
            target: t.object_id("chair").unwrap(),
            scene: t.scene_id("kitchen").unwrap(),
        }),
        ..BuildingSpec::new(BuildingKind::Apartment, 0)
    };
    let err = generate(&spec, &t).unwrap_err().to_string();
    assert!(err.contains("`chair` is not a target"), "{err}");
    let bad_table = "version = 1\n[targets.keys]\nsupports = { key_bowl = 1.0 }\n";
    let err = PlacementTable::from_toml_str(bad_table, "p.toml", &t)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("p.toml")
            && err.contains("targets.keys.supports")
            && err.contains("`key_bowl`"),
        "{err}"
    );
}

#[test]
fn viewpoints_stand_on_free_floor_and_look_into_the_room() {
    let t = tax();
    let w = generate(&BuildingSpec::new(BuildingKind::Apartment, 3), &t).unwrap();
    for r in &w.rooms {
        let vps = sample_viewpoints(&w, r.id, 6, 7);
        assert!(
            !vps.is_empty(),
            "room {} ({}) has no viewpoint",
            r.id.0,
            t.scene_name(r.scene)
        );
        for v in &vps {
            assert!(r.contains(Vec2::new(v.pose.x, v.pose.y)));
            assert!(v.tilt_rad < 0.0 && v.tilt_rad > -0.5);
            assert!(v.pan_rad.abs() <= 1.2 + 1e-6);
            let fp = garvey_core::geometry::OrientedBox::new(
                Vec2::new(v.pose.x, v.pose.y).extend(0.6),
                glam::Vec3::new(1.1, 0.7, 1.2),
                v.pose.yaw,
            );
            for o in w
                .objects
                .iter()
                .filter(|o| o.on.is_none() && o.bbox.center.z - o.bbox.half_extents.z < 1.3)
            {
                assert!(
                    !boxes_overlap(&fp, &o.bbox, 0.0),
                    "viewpoint inside a {}",
                    t.object_name(o.class)
                );
            }
        }
        assert_eq!(vps, sample_viewpoints(&w, r.id, 6, 7));
    }
}

/// Per-attempt failure rates of every grammar over its size range (run with --ignored
/// --nocapture when tuning grammars).
#[test]
#[ignore]
fn grammar_failure_rates() {
    use rand::Rng;
    let t = tax();
    for scene in t.scenes() {
        let (w0, w1, d0, d1) = layouts::size_range(scene);
        let mut fails = BTreeMap::new();
        let n = 60;
        for seed in 0..n {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let size = Vec2::new(rng.random_range(w0..=w1), rng.random_range(d0..=d1));
            let door_x = rng.random_range(0.8..size.x - 0.8);
            let slot = DoorSlot {
                side: layouts::Side::South,
                center: Vec2::new(door_x, 0.0),
                width_m: 1.0,
            };
            let mut ctx = RoomCtx::new(
                Vec2::ZERO,
                size,
                vec![slot],
                None,
                BuildingKind::Office,
                rng,
            );
            if std::env::var("GARVEY_LAYOUT_DEBUG").is_ok_and(|v| v == *scene) {
                eprintln!("--- seed {seed} size {size:?} door {door_x}");
            } else if std::env::var_os("GARVEY_LAYOUT_DEBUG").is_some() {
                continue;
            }
            if let Err(e) = layouts::lay_out(scene, &mut ctx) {
                if std::env::var_os("GARVEY_LAYOUT_DEBUG").is_some() {
                    eprintln!("=> {e}");
                }
                *fails.entry(e.0).or_insert(0) += 1;
            }
        }
        let total: i32 = fails.values().sum();
        if std::env::var("GARVEY_LAYOUT_DEBUG").is_ok_and(|v| v == *scene) {
            break;
        }
        println!(
            "{scene:16} {:5.1}% {:?}",
            100.0 * total as f32 / n as f32,
            fails
        );
    }
}

fn scene_of(w: &SimWorld, room: RoomId, t: &Taxonomy) -> String {
    t.scene_name(w.rooms[room.0 as usize].scene).to_string()
}

#[test]
fn target_scene_puts_the_target_in_a_room_of_that_class() {
    let t = tax();
    let keys = t.object_id("keys").unwrap();
    for (kind, scene) in [
        (BuildingKind::Apartment, "kitchen"),
        (BuildingKind::Apartment, "bathroom"),
        (BuildingKind::Office, "classroom"),
        (BuildingKind::Office, "printer_room"),
    ] {
        for seed in 0..4 {
            let spec = BuildingSpec {
                target_scene: Some(TargetScene {
                    target: keys,
                    scene: t.scene_id(scene).unwrap(),
                }),
                ..BuildingSpec::new(kind, seed)
            };
            let w = generate(&spec, &t).unwrap_or_else(|e| panic!("{scene} {seed}: {e}"));
            let found: Vec<&SimObject> = w.objects.iter().filter(|o| o.class == keys).collect();
            assert_eq!(found.len(), 1);
            assert_eq!(scene_of(&w, found[0].room, &t), scene, "seed {seed}");
            assert!(found[0].on.is_some(), "the keys lie on a support");
            assert_eq!(w, generate(&spec, &t).unwrap(), "deterministic");
        }
    }
}

#[test]
fn closed_scenes_shut_every_door_of_those_rooms() {
    let t = tax();
    let bathroom = t.scene_id("bathroom").unwrap();
    let wallet = t.object_id("wallet").unwrap();
    for seed in 0..6 {
        let spec = BuildingSpec {
            scenes: vec![bathroom],
            closed_scenes: vec![bathroom],
            target_scene: Some(TargetScene {
                target: wallet,
                scene: bathroom,
            }),
            ..BuildingSpec::new(BuildingKind::Apartment, seed)
        };
        let w = generate(&spec, &t).unwrap();
        let closed: Vec<RoomId> = w
            .rooms
            .iter()
            .filter(|r| r.scene == bathroom)
            .map(|r| r.id)
            .collect();
        assert!(!closed.is_empty());
        // No doorway record into a closed room...
        assert!(
            w.doorways
                .iter()
                .all(|d| !closed.contains(&d.a) && !closed.contains(&d.b)),
            "seed {seed}"
        );
        // ...and the rooms everyone else reaches do not include it (the reachability of
        // the floor grid, walls and door panels included).
        let map = w.floor_map(0.05);
        let reach = w.reachable_cells(&map, 0.3);
        let g = &map.grid;
        for r in &w.rooms {
            let n = (0..g.height)
                .flat_map(|y| (0..g.width).map(move |x| (x, y)))
                .filter(|&(x, y)| reach[y * g.width + x] && r.contains(g.center_of(x, y)))
                .count();
            assert_eq!(
                n > 0,
                !closed.contains(&r.id),
                "seed {seed}: room {} ({}) has {n} reachable cells",
                r.id.0,
                t.scene_name(r.scene)
            );
        }
        let target = w.objects.iter().find(|o| o.class == wallet).unwrap();
        assert!(closed.contains(&target.room));
    }
    // The spine cannot be closed.
    let spec = BuildingSpec {
        closed_scenes: vec![t.scene_id("corridor").unwrap()],
        ..BuildingSpec::new(BuildingKind::Office, 0)
    };
    let err = generate(&spec, &t).unwrap_err().to_string();
    assert!(
        err.contains("closed_scenes") && err.contains("corridor"),
        "{err}"
    );
}

#[test]
fn clutter_scales_the_small_things_and_keeps_the_furniture() {
    let t = tax();
    let count = |clutter: f32| -> (usize, usize) {
        let (mut small, mut furniture) = (0, 0);
        for seed in 0..6 {
            let spec = BuildingSpec {
                clutter,
                ..BuildingSpec::new(BuildingKind::Apartment, seed)
            };
            let w = generate(&spec, &t).unwrap();
            for o in &w.objects {
                match t.object_name(o.class) {
                    "bottle" | "box" | "plant" | "books" | "garbage_bin" | "towel" => small += 1,
                    "bed" | "sofa" | "toilet" | "fridge" | "stove" => furniture += 1,
                    _ => {}
                }
            }
        }
        (small, furniture)
    };
    let (none, f0) = count(0.0);
    let (typical, f1) = count(1.0);
    let (lots, f3) = count(3.0);
    assert!(none * 3 < typical, "clutter 0: {none}, 1: {typical}");
    assert!(
        lots as f32 > typical as f32 * 1.6,
        "clutter 1: {typical}, 3: {lots}"
    );
    assert_eq!((f0, f1), (f1, f3), "furniture does not depend on clutter");
    // Default clutter is the plain world.
    let a = generate(&BuildingSpec::new(BuildingKind::Office, 5), &t).unwrap();
    let b = generate(
        &BuildingSpec {
            clutter: 1.0,
            ..BuildingSpec::new(BuildingKind::Office, 5)
        },
        &t,
    )
    .unwrap();
    assert_eq!(a, b);
    let bad = BuildingSpec {
        clutter: f32::NAN,
        ..BuildingSpec::new(BuildingKind::Office, 5)
    };
    assert!(
        generate(&bad, &t)
            .unwrap_err()
            .to_string()
            .contains("clutter")
    );
}

#[test]
fn listed_scenes_stand_side_by_side_and_a_classroom_matches_its_conference_room() {
    let t = tax();
    let scenes = scenes_by_name(&["conference_room", "classroom"], &t).unwrap();
    let mut seat_gaps = Vec::new();
    for seed in 0..8 {
        let spec = BuildingSpec {
            rooms: Some(6),
            scenes: scenes.clone(),
            ..BuildingSpec::new(BuildingKind::Office, seed)
        };
        let w = generate(&spec, &t).unwrap();
        let find = |name: &str| {
            w.rooms
                .iter()
                .find(|r| t.scene_name(r.scene) == name)
                .unwrap()
        };
        let (a, b) = (find("conference_room"), find("classroom"));
        // Neighbours: their rectangles share a wall line (one wall thickness apart).
        let gap = (b.min.x - a.max.x).abs().min((a.min.x - b.max.x).abs());
        let same_side = (a.min.y < 0.0) == (b.min.y < 0.0);
        assert!(same_side && gap < 0.15, "seed {seed}: not neighbours");
        let chairs = |r: RoomId| {
            w.objects
                .iter()
                .filter(|o| o.room == r && t.object_name(o.class) == "chair")
                .count() as i32
        };
        seat_gaps.push((chairs(a.id) - chairs(b.id)).abs());
    }
    let mean = seat_gaps.iter().sum::<i32>() as f32 / seat_gaps.len() as f32;
    assert!(mean <= 3.0, "seat counts differ: {seat_gaps:?}");
}

#[test]
fn two_hundred_offices_and_apartments_generate() {
    let t = tax();
    let mut failures = Vec::new();
    for kind in [BuildingKind::Apartment, BuildingKind::Office] {
        for seed in 1000..1200 {
            if let Err(e) = generate(&BuildingSpec::new(kind, seed), &t) {
                failures.push(format!("{kind:?} {seed}: {e}"));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn lone_rooms_hold_the_entrance_key_dish_office_lockers_and_pillows() {
    // The single-room export feeds the scene classifier; it must see what the halls of
    // whole buildings hold, or it will not know a corridor by its key dish.
    let t = tax();
    let count = |scene: &str, class: &str| {
        let id = t.scene_id(scene).unwrap();
        let want = t.object_id(class).unwrap();
        (0..40u64)
            .filter(|&s| {
                generate_room(id, s, &t)
                    .objects
                    .iter()
                    .any(|o| o.class == want)
            })
            .count()
    };
    let corridor_dish = count("corridor", "key_dish");
    let living_dish = count("living_room", "key_dish");
    let corridor_locker = count("corridor", "locker");
    assert!(
        (12..=30).contains(&corridor_dish),
        "key dish in {corridor_dish}/40 corridors"
    );
    assert!(
        (6..=26).contains(&living_dish),
        "key dish in {living_dish}/40 living rooms"
    );
    assert!(
        corridor_locker >= 6,
        "lockers in {corridor_locker}/40 corridors"
    );
    assert_eq!(count("bedroom", "key_dish"), 0);
    // Pillows stand on sofa seats (they were once taller than the seat's clearance).
    let pillows = count("living_room", "pillow");
    assert!(pillows >= 10, "pillows in {pillows}/40 living rooms");
}

/// The room's scene and the support class a world's `target` lies on.
fn where_target_lies(w: &SimWorld, t: &Taxonomy, target: &str) -> (String, String) {
    let id = t.object_id(target).unwrap();
    let o = w.objects.iter().find(|o| o.class == id).expect("placed");
    let support = &w.objects[o.on.expect("on a support").0 as usize];
    let scene = w.rooms[o.room.0 as usize].scene;
    (
        t.scene_name(scene).to_string(),
        t.object_name(support.class).to_string(),
    )
}

#[test]
fn a_lost_target_is_never_where_the_table_makes_it_most_likely() {
    let t = tax();
    let mut in_dish = 0;
    for seed in 1..=10 {
        let table = BuildingSpec::new(BuildingKind::Apartment, seed);
        let lost = BuildingSpec {
            placement: TargetPlacement::Lost,
            target: Some(t.object_id("keys").unwrap()),
            ..table.clone()
        };
        let (a, b) = (generate(&table, &t).unwrap(), generate(&lost, &t).unwrap());
        // The key dish stands by the entrance, in the room every other one opens onto.
        let spine = t.scene_name(a.rooms[0].scene).to_string();
        let by_the_door = (spine, "key_dish".to_string());
        in_dish += usize::from(where_target_lies(&a, &t, "keys") == by_the_door);
        assert_ne!(
            where_target_lies(&b, &t, "keys"),
            by_the_door,
            "seed {seed}"
        );
        // And always where the chair can get within reach of it.
        let keys = t.object_id("keys").unwrap();
        let k = b.objects.iter().find(|o| o.class == keys).unwrap();
        let support = &b.objects[k.on.unwrap().0 as usize];
        let first = b
            .objects
            .iter()
            .position(|o| o.room == support.room)
            .unwrap();
        let key = (support.room.0 as usize, support.id.0 as usize - first);
        assert!(
            !supports_out_of_reach(&b, &mut ChairReach::new(&b), &t, |_| true).contains(&key),
            "seed {seed}: the lost keys are out of reach"
        );
        // The building is the same; only the targets moved.
        assert_eq!(a.rooms, b.rooms, "seed {seed}");
        assert_eq!(a.start, b.start);
    }
    assert!(
        in_dish >= 5,
        "by the table the keys are mostly in the dish: {in_dish}/10"
    );
}

#[test]
fn the_mission_target_lies_within_reach_by_the_plain_table_too() {
    let t = tax();
    let phone = t.object_id("phone").unwrap();
    let mut moved = 0;
    // Office seeds of the suite's range, where the table alone left most phones out of
    // the chair's reach.
    for seed in 1..=6 {
        let plain = BuildingSpec::new(BuildingKind::Office, seed);
        let mission = BuildingSpec {
            target: Some(phone),
            ..plain.clone()
        };
        let (a, b) = (
            generate(&plain, &t).unwrap(),
            generate(&mission, &t).unwrap(),
        );
        let mut reach = ChairReach::new(&b);
        assert!(
            supports_out_of_reach(&b, &mut reach, &t, |c| c == phone).is_empty(),
            "seed {seed}: the phone is out of reach"
        );
        moved += usize::from(a.objects != b.objects);
        // The building is the same; only the targets may have moved.
        assert_eq!(a.rooms, b.rooms, "seed {seed}");
        assert_eq!(a.start, b.start);
    }
    assert!(moved > 0, "no seed had its phone out of reach by the table");
}

#[test]
fn a_random_start_is_in_some_room_the_chair_can_reach_and_turn_in() {
    let t = tax();
    let mut rooms_started = std::collections::BTreeSet::new();
    for seed in 1..=12 {
        let entrance = generate(&BuildingSpec::new(BuildingKind::Apartment, seed), &t).unwrap();
        let spec = BuildingSpec {
            start: StartPlace::RandomRoom,
            ..BuildingSpec::new(BuildingKind::Apartment, seed)
        };
        let w = generate(&spec, &t).unwrap();
        assert_eq!(w, generate(&spec, &t).unwrap(), "seeded");
        assert_eq!(w.objects, entrance.objects, "the same building");
        let p = Vec2::new(w.start.x, w.start.y);
        let room = w.room_at(p).expect("inside a room");
        rooms_started.insert(t.scene_name(room.scene).to_string());
        // Reachable from the entrance with room to turn: the entrance's own flood fill
        // reaches it.
        let map = entrance.floor_map(0.05);
        let reach = entrance.reachable_cells(&map, reach::ROUTE_CLEARANCE_M);
        let (x, y) = map.grid.cell_of(p).unwrap();
        assert!(
            reach[y * map.grid.width + x],
            "seed {seed}: start {p} not reachable"
        );
        let cramped = occupancy::inflate(&map.grid, START_CLEARANCE_M);
        assert!(
            !cramped[y * map.grid.width + x],
            "seed {seed}: no room to turn at {p}"
        );
    }
    assert!(rooms_started.len() >= 3, "starts in {rooms_started:?}");
}
