//! Procedural buildings: floor plans ([`building`]), the composite-primitive furniture
//! library ([`furniture`]), one layout grammar per scene class ([`layouts`]), target
//! placement from `assets/placement.toml` ([`placement`]) and robot viewpoints
//! ([`viewpoints`]).
//!
//! Everything is deterministic per seed: one ChaCha8 stream per concern (plan, each room,
//! each retry, targets) derived from the seed, and no hash-map iteration anywhere.
//!
//! Defaults a user should know: apartments have 4–8 rooms, offices 6–12, counting the
//! corridor (or, in a 4–5 room apartment, the living room) every other room opens onto;
//! exactly one instance of each of the six target classes is placed per building; a room
//! whose grammar fails is retried with new sub-seeds up to
//! [`GenerateOptions::max_attempts`] times, and a floor plan whose room still fails is
//! replaced by another one up to [`GenerateOptions::max_plan_attempts`] times, each
//! failure logged as a warning.

pub mod building;
pub mod furniture;
pub mod layouts;
mod occupancy;
pub mod placement;
pub mod reach;
pub mod viewpoints;

pub use placement::PlacementTable;
pub use viewpoints::{Viewpoint, sample_looks_at, sample_viewpoints};

use crate::world::{RoomPlan, SimObject, SimObjectId, SimWorld, Wall};
use garvey_core::CoreError;
use garvey_core::ecs::RoomId;
use garvey_core::mission::BuildingKind;
use garvey_core::taxonomy::{ObjectClassId, ObjectKind, SceneClassId, Taxonomy};
use glam::Vec2;
use layouts::{DoorSlot, LayoutError, RoomCtx};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use reach::ChairReach;

/// What building to generate.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildingSpec {
    /// Apartment or office floor.
    pub kind: BuildingKind,
    /// World seed.
    pub seed: u64,
    /// Number of rooms including the corridor; the generator picks within the kind's
    /// range when absent.
    pub rooms: Option<u32>,
    /// Scene classes that must appear (others are chosen around them). When two or more
    /// are forced they stand side by side on one side of the spine, in this order (a
    /// conference room next to a classroom).
    pub scenes: Vec<SceneClassId>,
    /// Put this target class in a room of this scene class (the mission's
    /// `world.target_scene`); the room is added when the building lacks one.
    pub target_scene: Option<TargetScene>,
    /// Rooms of these scene classes get their doorways shut by a door panel (a wall
    /// across the opening, no doorway record), so nothing can enter them; the rooms are
    /// added when missing. The spine room (corridor, or a small flat's living room)
    /// cannot be closed.
    pub closed_scenes: Vec<SceneClassId>,
    /// Clutter multiplier: 0 = bare furniture, 1 = typical, 3 = very cluttered. Scales
    /// the optional small things (on supports and on the floor); furniture stays.
    pub clutter: f32,
    /// Where the targets lie: as the placement table says, or lost (never where the
    /// table makes them most likely).
    pub placement: TargetPlacement,
    /// Where the chair starts: at the entrance, or in a random room.
    pub start: StartPlace,
    /// The mission's target class: the one the placement keeps within the chair's reach,
    /// by the table or lost (a lost placement checks every target when absent; the
    /// table's, none).
    pub target: Option<ObjectClassId>,
}

/// Where the generator puts the targets (`[plugins.world] placement`, a suite's
/// `placement`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TargetPlacement {
    /// By the placement table's weights.
    #[default]
    Table,
    /// By the table's weights, but never on the support class, in the room, that holds
    /// the most weight (the keys never in the corridor's key dish): a lost object, where
    /// the first place a person looks has been looked at already.
    Lost,
}

/// Where the chair starts (`[plugins.world] start`, a suite's `start`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StartPlace {
    /// At the building's entrance, facing in.
    #[default]
    Entrance,
    /// In a room drawn at random among those the chair can reach from the entrance, at a
    /// random spot where it can turn in place, facing a random way.
    RandomRoom,
}

impl TargetPlacement {
    /// Its name in settings.
    pub fn name(self) -> &'static str {
        match self {
            TargetPlacement::Table => "table",
            TargetPlacement::Lost => "lost",
        }
    }
}

impl StartPlace {
    /// Its name in settings.
    pub fn name(self) -> &'static str {
        match self {
            StartPlace::Entrance => "entrance",
            StartPlace::RandomRoom => "random_room",
        }
    }
}

/// A target class pinned to a scene class.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TargetScene {
    /// The target class (kind `target` in the taxonomy).
    pub target: ObjectClassId,
    /// The scene class of the room it must lie in.
    pub scene: SceneClassId,
}

impl BuildingSpec {
    /// A spec with only a kind and a seed.
    pub fn new(kind: BuildingKind, seed: u64) -> Self {
        Self {
            kind,
            seed,
            rooms: None,
            scenes: Vec::new(),
            target_scene: None,
            closed_scenes: Vec::new(),
            clutter: 1.0,
            placement: TargetPlacement::Table,
            start: StartPlace::Entrance,
            target: None,
        }
    }
}

/// Knobs with sane defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct GenerateOptions {
    /// Instances of each target class per building.
    pub targets_per_class: u32,
    /// Layout attempts per room (new sub-seed each) before the floor plan is given up.
    pub max_attempts: u32,
    /// Floor plans tried (new sub-seed each, a warning for each failure) before the
    /// building fails with the last room's error.
    pub max_plan_attempts: u32,
}

impl Default for GenerateOptions {
    fn default() -> Self {
        Self {
            targets_per_class: 1,
            max_attempts: 8,
            max_plan_attempts: 6,
        }
    }
}

/// Why a world could not be generated.
#[derive(Debug, thiserror::Error)]
pub enum GenerateError {
    /// A class name the taxonomy does not know, a file that does not parse, ...
    #[error(transparent)]
    Core(#[from] CoreError),
    /// A room too small or too crowded for its grammar, after every retry.
    #[error(
        "room {room} ({scene}, {width_m:.1} x {depth_m:.1} m) could not be laid out after {attempts} attempts: {reason}"
    )]
    ImpossibleLayout {
        /// Room index.
        room: u32,
        /// Its scene class.
        scene: String,
        /// Clear width, metres.
        width_m: f32,
        /// Clear depth, metres.
        depth_m: f32,
        /// Attempts made.
        attempts: u32,
        /// The last grammar's complaint.
        reason: String,
    },
    /// A room count outside the building kind's range.
    #[error("{kind} buildings have {min}–{max} rooms, {rooms} were asked for")]
    RoomCount {
        /// "apartment" or "office".
        kind: &'static str,
        /// The count asked for.
        rooms: u32,
        /// Smallest allowed.
        min: u32,
        /// Largest allowed.
        max: u32,
    },
    /// More forced scene classes than rooms.
    #[error(
        "{scenes} scene classes were asked for but the building has only {rooms} rooms (one is the corridor); ask for more rooms or fewer scenes"
    )]
    TooManyScenes {
        /// Forced classes.
        scenes: usize,
        /// Rooms.
        rooms: u32,
    },
    /// A scene class id beyond the taxonomy.
    #[error("scene class id {0} is not in the taxonomy ({1} scene classes)")]
    SceneId(u16, usize),
    /// The taxonomy lacks a class the generator needs.
    #[error("the taxonomy has no object class `{0}`, which the generator needs")]
    MissingClass(String),
    /// No support surface could take a target.
    #[error("no free support surface for the target `{0}`")]
    NoSupportFor(String),
    /// The placement table says something impossible.
    #[error("{origin}: {message}")]
    Table {
        /// The file.
        origin: String,
        /// What is wrong.
        message: String,
    },
    /// `world.closed_scenes` names the spine room every other room opens onto.
    #[error(
        "world.closed_scenes: `{0}` is the room every other room opens onto in this building; closing it would shut the robot in"
    )]
    ClosedSpine(String),
    /// `world.target_scene` names a class that is not a search target.
    #[error("world.target_scene: `{0}` is not a target class of the taxonomy")]
    NotATarget(String),
    /// A clutter multiplier outside 0..5.
    #[error("world.clutter must be a number within 0..5, got {0}")]
    Clutter(f32),
    /// No support in any room of the pinned scene class could take the target.
    #[error("world.target_scene: no free support for `{target}` in any {scene} room")]
    NoSupportInScene {
        /// Target class.
        target: String,
        /// Scene class it was pinned to.
        scene: String,
    },
    /// A non-finite number where a pose or size belongs.
    #[error("{0} is not a finite number")]
    NotFinite(String),
    /// `start = "random_room"`, but no room has a spot the chair reaches from the
    /// entrance with room to turn.
    #[error(
        "world.start = \"random_room\": no room has a spot the chair can reach from the entrance and turn in"
    )]
    NoStart,
}

/// Scene class ids for names (a mission's `world.scenes`); the error names the unknown
/// class and suggests the nearest known one.
pub fn scenes_by_name<S: AsRef<str>>(
    names: &[S],
    taxonomy: &Taxonomy,
) -> Result<Vec<SceneClassId>, GenerateError> {
    names
        .iter()
        .map(|n| taxonomy.scene_id(n.as_ref()).map_err(GenerateError::from))
        .collect()
}

/// Scene classes of apartments every apartment has (when there is room).
/// Height of the wheelchair with its occupant (`WheelchairConfig::height_m`): anything
/// lower than this, even hung on a wall, is something the chair can hit, so it is in the
/// floor map and kept out of doorway approaches.
pub const CHAIR_HEIGHT_M: f32 = 1.3;
/// Things hung this little above the chair still count as in reach (the physics reports
/// contacts a few millimetres before touching; a picture at 1.304 m was hit).
pub const CHAIR_HEIGHT_MARGIN_M: f32 = 0.05;

const APARTMENT_ESSENTIAL: &[&str] = &["living_room", "kitchen", "bathroom", "bedroom"];
/// What else an apartment may have.
const APARTMENT_OPTIONAL: &[&str] = &[
    "bedroom",
    "dining_room",
    "home_office",
    "study_space",
    "recreation_room",
    "bathroom",
    "bedroom",
];
/// What every office floor has.
const OFFICE_ESSENTIAL: &[&str] = &["office", "conference_room", "office_kitchen"];
/// What else an office floor may have.
const OFFICE_OPTIONAL: &[&str] = &[
    "office",
    "classroom",
    "printer_room",
    "computer_room",
    "lab",
    "library",
    "lecture_theatre",
    "discussion_area",
    "dining_area",
    "rest_space",
    "study_space",
    "conference_room",
];

/// Room count range of a building kind.
pub fn room_range(kind: BuildingKind) -> (u32, u32) {
    match kind {
        BuildingKind::Apartment => (4, 8),
        BuildingKind::Office => (6, 12),
    }
}

fn kind_name(kind: BuildingKind) -> &'static str {
    match kind {
        BuildingKind::Apartment => "apartment",
        BuildingKind::Office => "office",
    }
}

/// A sub-seed for one concern of one world.
fn sub_seed(seed: u64, stream: u64, attempt: u64) -> u64 {
    // SplitMix64 over the three numbers.
    let mut z = seed
        ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ attempt.wrapping_mul(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Generates a building with the embedded placement table and default options.
pub fn generate(spec: &BuildingSpec, taxonomy: &Taxonomy) -> Result<SimWorld, GenerateError> {
    let table = PlacementTable::embedded(taxonomy)?;
    generate_with(spec, taxonomy, &table, &GenerateOptions::default())
}

/// Generates a building with an explicit placement table and options.
pub fn generate_with(
    spec: &BuildingSpec,
    taxonomy: &Taxonomy,
    table: &PlacementTable,
    options: &GenerateOptions,
) -> Result<SimWorld, GenerateError> {
    let scene_ids = spec
        .scenes
        .iter()
        .chain(&spec.closed_scenes)
        .chain(spec.target_scene.as_ref().map(|t| &t.scene));
    for s in scene_ids {
        if s.0 as usize >= taxonomy.num_scenes() {
            return Err(GenerateError::SceneId(s.0, taxonomy.num_scenes()));
        }
    }
    if let Some(t) = &spec.target_scene
        && (t.target.0 as usize >= taxonomy.num_objects()
            || taxonomy.object(t.target).kind != ObjectKind::Target)
    {
        let name = if (t.target.0 as usize) < taxonomy.num_objects() {
            taxonomy.object_name(t.target).to_string()
        } else {
            format!("object class id {}", t.target.0)
        };
        return Err(GenerateError::NotATarget(name));
    }
    if !(spec.clutter.is_finite() && (0.0..=5.0).contains(&spec.clutter)) {
        return Err(GenerateError::Clutter(spec.clutter));
    }
    let attempts = options.max_plan_attempts.max(1);
    for attempt in 0..attempts {
        // The first plan uses the seed itself, so a world that generates the first time
        // stays what it always was; later plans draw from sub-seeds of it.
        let base = if attempt == 0 {
            spec.seed
        } else {
            sub_seed(spec.seed, 7, attempt as u64)
        };
        match generate_plan(spec, base, taxonomy, table, options) {
            Err(
                e @ (GenerateError::ImpossibleLayout { .. }
                | GenerateError::NoSupportInScene { .. }
                | GenerateError::NoSupportFor(_)),
            ) if attempt + 1 < attempts => {
                tracing::warn!(
                    "{} seed {}: {e}; trying another floor plan (plan {}/{attempts})",
                    kind_name(spec.kind),
                    spec.seed,
                    attempt + 2
                );
            }
            other => return other,
        }
    }
    unreachable!("the last plan attempt returns")
}

/// One floor plan and its furnishing from the random streams of `base`.
fn generate_plan(
    spec: &BuildingSpec,
    base: u64,
    taxonomy: &Taxonomy,
    table: &PlacementTable,
    options: &GenerateOptions,
) -> Result<SimWorld, GenerateError> {
    let (min, max) = room_range(spec.kind);
    let mut rng = ChaCha8Rng::seed_from_u64(sub_seed(base, 1, 0));
    let name_of = |s: &SceneClassId| taxonomy.scene_name(*s).to_string();
    let listed: Vec<String> = spec.scenes.iter().map(name_of).collect();
    // The rooms the options need come after the listed ones (each once).
    let mut forced = listed.clone();
    let target_scene = spec.target_scene.map(|t| name_of(&t.scene));
    let closed: Vec<String> = spec.closed_scenes.iter().map(name_of).collect();
    for extra in target_scene.iter().chain(&closed) {
        if !forced.contains(extra) {
            forced.push(extra.clone());
        }
    }
    let rooms = match spec.rooms {
        Some(n) if !(min..=max).contains(&n) => {
            return Err(GenerateError::RoomCount {
                kind: kind_name(spec.kind),
                rooms: n,
                min,
                max,
            });
        }
        Some(n) => n,
        None => rng
            .random_range(min..=max)
            .max((forced.len() as u32 + 1).min(max)),
    };
    let (scenes, together) = choose_scenes(spec.kind, rooms, &forced, listed.len(), &mut rng)?;
    if let Some(c) = closed.iter().find(|c| **c == scenes[0]) {
        return Err(GenerateError::ClosedSpine(c.clone()));
    }
    let mut plan = building::plan(&scenes, together.clone(), &mut rng);
    let start = plan.start;
    let entrance = (spec.kind == BuildingKind::Apartment).then(|| Vec2::new(start.x, start.y));
    // A classroom next to a forced conference room gets about its number of seats, so
    // only the arrangement tells the two apart.
    let mut order: Vec<usize> = (0..plan.rooms.len()).collect();
    let pair = matched_pair(&scenes, &together);
    if let Some((conference, _)) = pair {
        order.retain(|&i| i != conference);
        order.insert(0, conference);
    }
    let mut ctxs: Vec<Option<RoomCtx>> = (0..plan.rooms.len()).map(|_| None).collect();
    for &i in &order {
        let room = &plan.rooms[i];
        let (lo, hi) = room.interior();
        let doors: Vec<DoorSlot> = plan
            .doorways
            .iter()
            .filter(|d| d.a.0 as usize == i || d.b.0 as usize == i)
            .map(|d| DoorSlot {
                side: building::door_side(lo, hi, d.center),
                center: d.center,
                width_m: d.width_m,
            })
            .collect();
        let entrance = if i == 0 { entrance } else { None };
        let start_zone = (i == 0).then_some(Vec2::new(start.x, start.y));
        let seats_hint = match pair {
            Some((conference, classroom)) if classroom == i => ctxs[conference]
                .as_ref()
                .map(|c: &RoomCtx| c.of_class("chair").len()),
            _ => None,
        };
        let ctx = lay_out_room(
            i as u32,
            &room.scene,
            RoomShape { lo, hi, doors },
            entrance,
            start_zone,
            spec.kind,
            base,
            options.max_attempts,
            RoomExtras {
                clutter: spec.clutter,
                seats_hint,
            },
        )?;
        ctxs[i] = Some(ctx);
    }
    let furnished: Vec<RoomCtx> = ctxs.into_iter().flatten().collect();
    let mut target_rng = ChaCha8Rng::seed_from_u64(sub_seed(base, 3, 0));
    let pinned = spec.target_scene.map(|t| placement::PinnedTarget {
        target: taxonomy.object_name(t.target).to_string(),
        scene: name_of(&t.scene),
    });
    let lost = spec.placement == TargetPlacement::Lost;
    let room_plans: Vec<RoomPlan> = plan
        .rooms
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let (lo, hi) = r.interior();
            Ok(RoomPlan {
                id: RoomId(i as u16),
                scene: taxonomy.scene_id(&r.scene)?,
                min: lo,
                max: hi,
            })
        })
        .collect::<Result<_, GenerateError>>()?;
    // Closed rooms: a door panel across every opening of theirs, and no doorway record,
    // so neither the physics nor a planner reading the room graph gets in.
    let is_closed = |r: RoomId| closed.contains(&scenes[r.0 as usize]);
    let (shut, open): (Vec<_>, Vec<_>) = plan
        .doorways
        .drain(..)
        .partition(|d| is_closed(d.a) || is_closed(d.b));
    plan.doorways = open;
    let mut base_walls = plan.walls;
    for d in &shut {
        base_walls.push(building::door_panel(d, &plan.rooms[d.b.0 as usize]));
    }
    // Targets on the furnished rooms; a mission's (or lost) target whose support no chair
    // gets near is placed again without that support.
    let mut unreachable_supports: Vec<(usize, usize)> = Vec::new();
    // Built once: moving the targets changes none of it.
    let mut reach: Option<ChairReach> = None;
    let mut tries = 0;
    let mut world = loop {
        tries += 1;
        let mut ctxs = furnished.clone();
        placement::place_targets(
            &mut ctxs,
            &scenes,
            taxonomy,
            table,
            options.targets_per_class,
            true,
            pinned.as_ref(),
            placement::Avoid {
                most_likely: lost,
                supports: &unreachable_supports,
            },
            &mut target_rng,
        )?;
        let mut walls = base_walls.clone();
        let objects = collect_objects(&ctxs, taxonomy, &mut walls)?;
        let world = SimWorld {
            seed: spec.seed,
            kind: spec.kind,
            rooms: room_plans.clone(),
            walls,
            doorways: plan.doorways.clone(),
            objects,
            start,
            ceiling_m: building::WALL_HEIGHT_M,
        };
        // A mission's target lies where the chair can get within reach of it, by the
        // table as when lost: offices people in wheelchairs work in are built to be
        // accessible, and a suite's target out of reach made 60 % of the office episodes
        // invalid. Exports (no mission target) keep the table's placement as it is.
        let keeps_in_reach = lost || spec.target.is_some();
        if !keeps_in_reach || tries >= LOST_PLACEMENT_TRIES {
            break world;
        }
        // The mission's target (every target without one), but not one pinned to a scene:
        // that stays where it was pinned.
        let pinned_class = pinned
            .as_ref()
            .and_then(|p| taxonomy.object_id(&p.target).ok());
        let checked =
            |c: ObjectClassId| spec.target.is_none_or(|t| t == c) && Some(c) != pinned_class;
        let reach = reach.get_or_insert_with(|| ChairReach::new(&world));
        let mut far = supports_out_of_reach(&world, reach, taxonomy, checked);
        far.retain(|s| !unreachable_supports.contains(s));
        if far.is_empty() {
            break world;
        }
        unreachable_supports.extend(far);
    };
    if spec.start == StartPlace::RandomRoom {
        // Its own stream, so the building itself is the one the entrance start gets.
        let mut rng = ChaCha8Rng::seed_from_u64(sub_seed(base, 5, 0));
        let reach = reach.get_or_insert_with(|| ChairReach::new(&world));
        world.start = random_start(&world, reach, &mut rng).ok_or(GenerateError::NoStart)?;
    }
    world.validate(taxonomy).map_err(GenerateError::NotFinite)?;
    Ok(world)
}

/// Placements of a mission's targets tried, each without the supports found out of
/// reach before, until one keeps what it has.
const LOST_PLACEMENT_TRIES: usize = 24;

/// Within reach of a target, metres: inside the search's 1.2 m.
const REACH_M: f32 = 1.15;

/// The supports, as (room index, index in the room's furniture), of the targets of the
/// `checked` classes no pose within reach ([`REACH_M`]) of which the chair's rectangle
/// has a route to from the start (the search's route planner on the true plan: what
/// makes an episode valid).
fn supports_out_of_reach(
    world: &SimWorld,
    reach: &mut ChairReach,
    taxonomy: &Taxonomy,
    checked: impl Fn(ObjectClassId) -> bool,
) -> Vec<(usize, usize)> {
    let first_of_room = |r: RoomId| world.objects.iter().position(|o| o.room == r).unwrap_or(0);
    world
        .objects
        .iter()
        .filter(|o| taxonomy.object(o.class).kind == ObjectKind::Target && checked(o.class))
        .filter_map(|o| {
            let support = &world.objects[o.on?.0 as usize];
            let position = Vec2::new(o.bbox.center.x, o.bbox.center.y);
            (!reach.within_reach(position, REACH_M)).then(|| {
                let r = support.room;
                (r.0 as usize, support.id.0 as usize - first_of_room(r))
            })
        })
        .collect()
}

/// Clearance round a random start, metres: the chair's 1.1 x 0.7 m rectangle turns in a
/// 0.65 m disc, and the route planner's margin comes on top.
const START_CLEARANCE_M: f32 = 0.75;

/// Draws of a random start before the generator gives up.
const START_DRAWS: usize = 32;

/// A start for [`StartPlace::RandomRoom`]: a room drawn uniformly among those with a cell
/// the chair reaches from the entrance (a disc of [`reach::ROUTE_CLEARANCE_M`]) and that
/// has [`START_CLEARANCE_M`] round, then such a cell of it uniformly, facing a uniform
/// heading; drawn again until the chair's rectangle has a route from it to the entrance
/// (the search's route planner: a disc's way alone left 4 of 30 apartments, keys seeds
/// 1-30, with a start no route leaves, and their episodes were not run). `None` when
/// no draw has one.
fn random_start(
    world: &SimWorld,
    reach: &mut ChairReach,
    rng: &mut ChaCha8Rng,
) -> Option<garvey_core::frames::Pose2> {
    let cramped = occupancy::inflate(&reach.map.grid, START_CLEARANCE_M);
    let g = &reach.map.grid;
    let mut spots_of_room: Vec<Vec<Vec2>> = vec![Vec::new(); world.rooms.len()];
    let starts = (0..reach.reachable.len()).filter(|&i| reach.reachable[i] && !cramped[i]);
    for i in starts {
        let p = g.center_of(i % g.width, i / g.width);
        if let Some(k) = world
            .rooms
            .iter()
            .position(|r| p.cmpge(r.min).all() && p.cmple(r.max).all())
        {
            spots_of_room[k].push(p);
        }
    }
    let rooms: Vec<Vec<Vec2>> = spots_of_room
        .into_iter()
        .filter(|c| !c.is_empty())
        .collect();
    if rooms.is_empty() {
        return None;
    }
    let home = Vec2::new(world.start.x, world.start.y);
    (0..START_DRAWS).find_map(|_| {
        let spots = &rooms[rng.random_range(0..rooms.len())];
        let p = spots[rng.random_range(0..spots.len())];
        let yaw = rng.random_range(-std::f32::consts::PI..std::f32::consts::PI);
        let pose = garvey_core::frames::Pose2::new(p.x, p.y, yaw);
        reach.has_route(pose, home, 0.5).then_some(pose)
    })
}

/// In the block of rooms forced side by side, the first conference room and classroom
/// (room indices): the classroom is then laid out with the conference room's seat count.
fn matched_pair(scenes: &[String], together: &std::ops::Range<usize>) -> Option<(usize, usize)> {
    let find = |name: &str| together.clone().find(|&i| scenes[i] == name);
    Some((find("conference_room")?, find("classroom")?))
}

/// A room's clear floor and its doorways.
struct RoomShape {
    lo: Vec2,
    hi: Vec2,
    doors: Vec<DoorSlot>,
}

/// Per-room knobs from the building spec.
#[derive(Debug, Clone, Copy)]
struct RoomExtras {
    /// Clutter multiplier.
    clutter: f32,
    /// Seats a seating grammar should aim for.
    seats_hint: Option<usize>,
}

impl Default for RoomExtras {
    fn default() -> Self {
        Self {
            clutter: 1.0,
            seats_hint: None,
        }
    }
}

/// Runs a room's grammar, retrying with new sub-seeds.
#[allow(clippy::too_many_arguments)]
fn lay_out_room(
    index: u32,
    scene: &str,
    shape: RoomShape,
    entrance: Option<Vec2>,
    start_zone: Option<Vec2>,
    kind: BuildingKind,
    seed: u64,
    max_attempts: u32,
    extras: RoomExtras,
) -> Result<RoomCtx, GenerateError> {
    let RoomShape { lo, hi, doors } = shape;
    let mut last = LayoutError(String::new());
    let attempts = max_attempts.max(1);
    for attempt in 0..attempts {
        let rng = ChaCha8Rng::seed_from_u64(sub_seed(seed, 100 + index as u64, attempt as u64));
        let mut ctx = RoomCtx::new(lo, hi, doors.clone(), entrance, kind, rng);
        ctx.clutter = extras.clutter;
        ctx.seats_hint = extras.seats_hint;
        if let Some(s) = start_zone {
            // The robot's starting spot stays clear in every building.
            ctx.keep_clear
                .push((s - Vec2::splat(0.8), s + Vec2::splat(0.8)));
        }
        match layouts::lay_out(scene, &mut ctx) {
            Ok(()) => return Ok(ctx),
            Err(e) => {
                let size = hi - lo;
                if attempt + 1 < attempts {
                    // Routine: most buildings retry a room or two; only giving up is news.
                    tracing::debug!(
                        "layout of room {index} ({scene}, {:.1} x {:.1} m) failed: {e}; retrying with another sub-seed (attempt {}/{attempts})",
                        size.x,
                        size.y,
                        attempt + 2
                    );
                } else {
                    tracing::warn!(
                        "layout of room {index} ({scene}, {:.1} x {:.1} m) failed: {e}; giving up after {attempts} attempts",
                        size.x,
                        size.y
                    );
                }
                last = e;
            }
        }
    }
    let size = hi - lo;
    Err(GenerateError::ImpossibleLayout {
        room: index,
        scene: scene.to_string(),
        width_m: size.x,
        depth_m: size.y,
        attempts,
        reason: last.0,
    })
}

/// The scene classes of a building's rooms, spine first, and the index range of the rooms
/// that stand side by side: the first `listed` forced classes, when there are two or more.
fn choose_scenes(
    kind: BuildingKind,
    rooms: u32,
    forced: &[String],
    listed: usize,
    rng: &mut ChaCha8Rng,
) -> Result<(Vec<String>, std::ops::Range<usize>), GenerateError> {
    let (essential, optional) = match kind {
        BuildingKind::Apartment => (APARTMENT_ESSENTIAL, APARTMENT_OPTIONAL),
        BuildingKind::Office => (OFFICE_ESSENTIAL, OFFICE_OPTIONAL),
    };
    let mut forced: Vec<String> = forced.to_vec();
    let mut listed = listed.min(forced.len());
    let spine =
        if kind == BuildingKind::Apartment && rooms <= 5 && !forced.iter().any(|s| s == "corridor")
        {
            // A small flat: the living room is the hall every room opens onto.
            "living_room"
        } else {
            "corridor"
        };
    if let Some(k) = forced.iter().position(|s| s == spine) {
        forced.remove(k);
        if k < listed {
            listed -= 1;
        }
    }
    let others = rooms as usize - 1;
    if forced.len() > others {
        return Err(GenerateError::TooManyScenes {
            scenes: forced.len() + 1,
            rooms,
        });
    }
    let mut list = forced;
    for e in essential {
        if list.len() < others && *e != spine && !list.iter().any(|s| s == e) {
            list.push(e.to_string());
        }
    }
    let mut pool: Vec<&str> = optional.to_vec();
    pool.shuffle(rng);
    let mut k = 0;
    while list.len() < others {
        list.push(pool[k % pool.len()].to_string());
        k += 1;
    }
    let together = if listed >= 2 {
        // The listed block stays in order; the rest is shuffled around it.
        let block: Vec<String> = list.drain(..listed).collect();
        list.shuffle(rng);
        let at = rng.random_range(0..=list.len());
        list.splice(at..at, block);
        1 + at..1 + at + listed
    } else {
        list.shuffle(rng);
        0..0
    };
    let mut out = vec![spine.to_string()];
    out.extend(list);
    Ok((out, together))
}

/// Turns the rooms' placements into world objects (ids in room order) and their risers
/// into walls.
fn collect_objects(
    ctxs: &[RoomCtx],
    taxonomy: &Taxonomy,
    walls: &mut Vec<Wall>,
) -> Result<Vec<SimObject>, GenerateError> {
    let mut objects = Vec::new();
    for (r, ctx) in ctxs.iter().enumerate() {
        let base = objects.len() as u32;
        walls.extend(ctx.risers.iter().copied());
        for p in &ctx.placed {
            let class = taxonomy
                .object_id(p.template.class)
                .map_err(|_| GenerateError::MissingClass(p.template.class.to_string()))?;
            let map_from_local =
                garvey_core::frames::RigidTransform::from_yaw_translation(p.yaw, p.base);
            let parts = p
                .template
                .parts
                .iter()
                .map(|part| crate::world::Part {
                    pose: map_from_local * part.pose,
                    ..*part
                })
                .collect();
            let support = taxonomy.object(class).support
                || matches!(taxonomy.object(class).kind, ObjectKind::Furniture)
                    && !p.template.surfaces.is_empty();
            objects.push(SimObject {
                id: SimObjectId(objects.len() as u32),
                class,
                room: RoomId(r as u16),
                bbox: p.bbox,
                parts,
                support_top_m: (support && !p.template.surfaces.is_empty())
                    .then(|| p.template.surfaces[0].z_m + p.base.z),
                on: p.on.map(|i| SimObjectId(base + i as u32)),
            });
        }
    }
    Ok(objects)
}

/// A single furnished room of `scene` with its walls (one doorway in the south wall), for
/// datasets that want many rooms of one class quickly. Never fails for a scene class of
/// the embedded taxonomy: a failing size is retried with the next seeds.
///
/// # Panics
/// If `scene` is not a scene class of `taxonomy`.
pub fn generate_room(scene: SceneClassId, seed: u64, taxonomy: &Taxonomy) -> SimWorld {
    for k in 0..64u64 {
        if let Ok(w) = try_generate_room(
            scene,
            seed.wrapping_add(k.wrapping_mul(0x5851_F42D_4C95_7F2D)),
            None,
            taxonomy,
        ) {
            return w;
        }
    }
    panic!(
        "no layout of `{}` succeeded in 64 seeds; its grammar and size range disagree",
        taxonomy.scene_name(scene)
    )
}

/// The kind of building a lone room of `scene` is furnished for: office scenes as in an
/// office, home scenes as in an apartment, and corridors (and the scenes both have) as
/// either, so lockers and the key dish both reach the exported data.
fn single_room_kind(scene: &str, rng: &mut ChaCha8Rng) -> BuildingKind {
    let home = scene == "living_room"
        || APARTMENT_ESSENTIAL.contains(&scene)
        || APARTMENT_OPTIONAL.contains(&scene);
    let office = OFFICE_ESSENTIAL.contains(&scene) || OFFICE_OPTIONAL.contains(&scene);
    match (home, office) {
        (true, false) => BuildingKind::Apartment,
        (false, true) => BuildingKind::Office,
        _ if rng.random_bool(0.5) => BuildingKind::Apartment,
        _ => BuildingKind::Office,
    }
}

/// A single furnished room of `scene`, of clear size `size_m` (or a size from the class's
/// range), with walls and an opening in the south wall (no doorway record: there is no
/// second room). Targets are placed as in a building (one of each class), except those
/// no support of the room can take.
pub fn try_generate_room(
    scene: SceneClassId,
    seed: u64,
    size_m: Option<Vec2>,
    taxonomy: &Taxonomy,
) -> Result<SimWorld, GenerateError> {
    if scene.0 as usize >= taxonomy.num_scenes() {
        return Err(GenerateError::SceneId(scene.0, taxonomy.num_scenes()));
    }
    let name = taxonomy.scene_name(scene).to_string();
    let mut rng = ChaCha8Rng::seed_from_u64(sub_seed(seed, 2, 0));
    let size = match size_m {
        Some(s) if !s.is_finite() => {
            return Err(GenerateError::NotFinite(format!("room size {s}")));
        }
        Some(s) => s,
        None => {
            let (w0, w1, d0, d1) = layouts::size_range(&name);
            // Corridors alone are short.
            let w1 = if name == "corridor" { w0 + 2.0 } else { w1 };
            Vec2::new(
                furniture::uniform(&mut rng, w0, w1),
                furniture::uniform(&mut rng, d0, d1),
            )
        }
    };
    let size = (size * 10.0).round() / 10.0;
    let t = building::WALL_THICKNESS_M;
    let lo = Vec2::ZERO;
    let hi = size;
    let door_x = (size.x * 0.5).clamp(0.0, size.x);
    let slot = DoorSlot {
        side: layouts::Side::South,
        center: Vec2::new(door_x, 0.0),
        width_m: building::DOOR_WIDTH_M,
    };
    let kind = single_room_kind(&name, &mut rng);
    // An apartment's entrance is in its spine (a corridor, or the living room of a small
    // flat), 0.8 m inside the west wall as in `building::plan`; without it the exported
    // rooms would never hold the key dish that every real hall has.
    let entrance_chance = match (kind, name.as_str()) {
        (BuildingKind::Apartment, "corridor") => 0.7,
        (BuildingKind::Apartment, "living_room") => 0.4,
        _ => 0.0,
    };
    let entrance = rng
        .random_bool(entrance_chance)
        .then(|| Vec2::new(lo.x + 0.8, (lo.y + hi.y) * 0.5));
    let ctx = lay_out_room(
        0,
        &name,
        RoomShape {
            lo,
            hi,
            doors: vec![slot],
        },
        entrance,
        None,
        kind,
        seed,
        GenerateOptions::default().max_attempts,
        RoomExtras::default(),
    )?;
    let mut ctxs = vec![ctx];
    let table = PlacementTable::embedded(taxonomy)?;
    placement::place_targets(
        &mut ctxs,
        std::slice::from_ref(&name),
        taxonomy,
        &table,
        1,
        false,
        None,
        placement::Avoid::default(),
        &mut rng,
    )?;
    let material = layouts::wall_material(&mut rng);
    let h = building::WALL_HEIGHT_M;
    let (a, b) = (lo - Vec2::splat(t * 0.5), hi + Vec2::splat(t * 0.5));
    let hw = building::DOOR_WIDTH_M * 0.5;
    let wall = |p: Vec2, q: Vec2| Wall {
        a: p,
        b: q,
        thickness_m: t,
        height_m: h,
        material,
    };
    let mut walls = vec![
        wall(Vec2::new(a.x - t * 0.5, a.y), Vec2::new(door_x - hw, a.y)),
        wall(Vec2::new(door_x + hw, a.y), Vec2::new(b.x + t * 0.5, a.y)),
        wall(Vec2::new(a.x - t * 0.5, b.y), Vec2::new(b.x + t * 0.5, b.y)),
        wall(Vec2::new(a.x, a.y), Vec2::new(a.x, b.y)),
        wall(Vec2::new(b.x, a.y), Vec2::new(b.x, b.y)),
    ];
    let objects = collect_objects(&ctxs, taxonomy, &mut walls)?;
    let start = garvey_core::frames::Pose2::new(door_x, 0.6, std::f32::consts::FRAC_PI_2);
    Ok(SimWorld {
        seed,
        kind,
        rooms: vec![RoomPlan {
            id: RoomId(0),
            scene,
            min: lo,
            max: hi,
        }],
        walls,
        doorways: Vec::new(),
        objects,
        start,
        ceiling_m: h,
    })
}

#[cfg(test)]
mod tests;
