//! Target placement: the six small search targets on support surfaces, with probabilities
//! per scene class and support class read from `assets/placement.toml` (documented there).
//! The table is the true placement rule of every generated world, so it is inspectable.

use super::GenerateError;
use super::furniture::{self, SizeHint};
use super::layouts::RoomCtx;
use garvey_core::taxonomy::{ObjectKind, Taxonomy};
use garvey_core::toml_error::config_error;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;
use std::collections::BTreeMap;

/// The placement table that ships with garvey.
pub const EMBEDDED_PLACEMENT: &str = include_str!("../../../assets/placement.toml");

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct PlacementFile {
    version: u32,
    targets: BTreeMap<String, TargetRuleFile>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct TargetRuleFile {
    #[serde(default)]
    other_scenes: f32,
    #[serde(default)]
    scenes: BTreeMap<String, f32>,
    #[serde(default)]
    supports: BTreeMap<String, f32>,
}

/// Where one target class lies: weights per scene class and per support class.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetRule {
    /// Target class name.
    pub target: String,
    /// Weight of a room of a scene class not in `scenes`.
    pub other_scenes: f32,
    /// Weight per scene class name.
    pub scenes: BTreeMap<String, f32>,
    /// Weight per support class name (absent: never).
    pub supports: BTreeMap<String, f32>,
}

impl TargetRule {
    /// The weight of a surface of class `support` in a room of class `scene`.
    pub fn weight(&self, scene: &str, support: &str) -> f32 {
        let s = self.scenes.get(scene).copied().unwrap_or(self.other_scenes);
        let o = self.supports.get(support).copied().unwrap_or(0.0);
        s * o
    }
}

/// The parsed and checked placement table.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacementTable {
    /// One rule per target class, in the file's (name) order.
    pub rules: Vec<TargetRule>,
}

impl PlacementTable {
    /// The embedded `assets/placement.toml`.
    pub fn embedded(taxonomy: &Taxonomy) -> Result<Self, GenerateError> {
        Self::from_toml_str(
            EMBEDDED_PLACEMENT,
            "assets/placement.toml (embedded)",
            taxonomy,
        )
    }

    /// Loads a placement table file.
    pub fn load(path: &std::path::Path, taxonomy: &Taxonomy) -> Result<Self, GenerateError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| GenerateError::Core(garvey_core::CoreError::io(path, e)))?;
        Self::from_toml_str(&text, &path.display().to_string(), taxonomy)
    }

    /// Parses a table and checks every name against the taxonomy; `origin` names it in
    /// errors.
    pub fn from_toml_str(
        text: &str,
        origin: &str,
        taxonomy: &Taxonomy,
    ) -> Result<Self, GenerateError> {
        let file: PlacementFile = toml::from_str(text)
            .map_err(|e| GenerateError::Core(config_error(origin, text, &e)))?;
        let invalid = |message: String| GenerateError::Table {
            origin: origin.to_string(),
            message,
        };
        if file.version != 1 {
            return Err(invalid(format!(
                "unsupported placement table version {}",
                file.version
            )));
        }
        let mut rules = Vec::new();
        for (target, rule) in file.targets {
            let id = taxonomy
                .object_id(&target)
                .map_err(|e| invalid(format!("targets.{target}: {e}")))?;
            if taxonomy.object(id).kind != ObjectKind::Target {
                return Err(invalid(format!(
                    "targets.{target}: `{target}` is not a target class"
                )));
            }
            for scene in rule.scenes.keys() {
                taxonomy
                    .scene_id(scene)
                    .map_err(|e| invalid(format!("targets.{target}.scenes: {e}")))?;
            }
            for (support, w) in &rule.supports {
                let sid = taxonomy
                    .object_id(support)
                    .map_err(|e| invalid(format!("targets.{target}.supports: {e}")))?;
                if !taxonomy.object(sid).support {
                    return Err(invalid(format!(
                        "targets.{target}.supports: `{support}` is not a support class in the taxonomy"
                    )));
                }
                if !(w.is_finite() && *w >= 0.0) {
                    return Err(invalid(format!(
                        "targets.{target}.supports.{support}: weight must be a non-negative number, got {w}"
                    )));
                }
            }
            for (scene, w) in &rule.scenes {
                if !(w.is_finite() && *w >= 0.0) {
                    return Err(invalid(format!(
                        "targets.{target}.scenes.{scene}: weight must be a non-negative number, got {w}"
                    )));
                }
            }
            if !(rule.other_scenes.is_finite() && rule.other_scenes >= 0.0) {
                return Err(invalid(format!(
                    "targets.{target}.other_scenes: must be a non-negative number"
                )));
            }
            rules.push(TargetRule {
                target,
                other_scenes: rule.other_scenes,
                scenes: rule.scenes,
                supports: rule.supports,
            });
        }
        Ok(Self { rules })
    }

    /// The rule of a target class.
    pub fn rule(&self, target: &str) -> Option<&TargetRule> {
        self.rules.iter().find(|r| r.target == target)
    }
}

/// A target class that must lie in a room of one scene class (a mission's
/// `world.target_scene`), whatever the table says.
#[derive(Debug, Clone, PartialEq)]
pub struct PinnedTarget {
    /// Target class name.
    pub target: String,
    /// Scene class name of the rooms it may lie in.
    pub scene: String,
}

/// Puts `template` on one of `candidates` (room, object, surface, weight), drawn by
/// weight, the next draw when a surface has no room. Whether one took it.
fn place_weighted(
    rooms: &mut [RoomCtx],
    mut candidates: Vec<(usize, usize, usize, f32)>,
    template: &furniture::Template,
    rng: &mut ChaCha8Rng,
) -> bool {
    while !candidates.is_empty() {
        let total: f32 = candidates.iter().map(|c| c.3).sum();
        if total <= 0.0 {
            break;
        }
        let mut pick = rng.random::<f32>() * total;
        let mut k = candidates.len() - 1;
        for (j, c) in candidates.iter().enumerate() {
            if pick < c.3 {
                k = j;
                break;
            }
            pick -= c.3;
        }
        let (r, i, s, _) = candidates[k];
        if rooms[r].place_on(i, s, template.clone(), 12).is_some() {
            return true;
        }
        candidates.remove(k);
    }
    false
}

/// Supports a placement stays off.
#[derive(Debug, Clone, Copy, Default)]
pub struct Avoid<'a> {
    /// A lost target: never on the support class, in the room, the table makes most
    /// likely.
    pub most_likely: bool,
    /// These supports (room index, index in the room's furniture): out of the chair's
    /// reach, found on an earlier try.
    pub supports: &'a [(usize, usize)],
}

/// A lost target's candidates: those of the support class, in the room, whose
/// candidates hold the most weight (ties: the first) are dropped, unless nothing with a
/// positive weight would be left.
fn drop_most_likely(candidates: &mut Vec<(usize, usize, usize, f32)>, rooms: &[RoomCtx]) {
    let class = |c: &(usize, usize, usize, f32)| (c.0, rooms[c.0].placed[c.1].template.class);
    let mut totals: Vec<((usize, &str), f32)> = Vec::new();
    for c in candidates.iter().filter(|c| c.3 > 0.0) {
        match totals.iter_mut().find(|t| t.0 == class(c)) {
            Some(t) => t.1 += c.3,
            None => totals.push((class(c), c.3)),
        }
    }
    if totals.len() < 2 {
        return;
    }
    let most = totals
        .iter()
        .fold(totals[0], |best, t| if t.1 > best.1 { *t } else { best })
        .0;
    candidates.retain(|c| class(c) != most);
}

/// Places `per_class` instances of every target class of the taxonomy on the rooms'
/// supports. `scenes[i]` is room `i`'s scene class name. Unless `strict`, a target no
/// support can take is left out instead of failing. A `pinned` target only considers
/// the rooms of its scene class: the table's weights among their supports, or any of
/// their supports when the table gives them none. `avoid` keeps targets off supports
/// (a lost target's most likely one, those out of reach).
#[allow(clippy::too_many_arguments)]
pub fn place_targets(
    rooms: &mut [RoomCtx],
    scenes: &[String],
    taxonomy: &Taxonomy,
    table: &PlacementTable,
    per_class: u32,
    strict: bool,
    pinned: Option<&PinnedTarget>,
    avoid: Avoid,
    rng: &mut ChaCha8Rng,
) -> Result<(), GenerateError> {
    let mut targets: Vec<String> = taxonomy
        .objects_of_kind(ObjectKind::Target)
        .map(|id| taxonomy.object_name(id).to_string())
        .collect();
    if let Some(k) = pinned.and_then(|p| targets.iter().position(|t| *t == p.target)) {
        // The pinned target first, before the others take its rooms' free surfaces.
        let t = targets.remove(k);
        targets.insert(0, t);
    }
    for target in &targets {
        for _ in 0..per_class {
            let only = pinned
                .filter(|p| p.target == *target)
                .map(|p| p.scene.as_str());
            match place_one(rooms, scenes, target, table.rule(target), only, avoid, rng) {
                // A single small room (a bathroom) may not hold all six targets.
                Err(GenerateError::NoSupportFor(t)) if !strict => {
                    tracing::debug!("no free support for `{t}` in this room; left out");
                }
                other => other?,
            }
        }
    }
    Ok(())
}

fn place_one(
    rooms: &mut [RoomCtx],
    scenes: &[String],
    target: &str,
    rule: Option<&TargetRule>,
    only_scene: Option<&str>,
    avoid: Avoid,
    rng: &mut ChaCha8Rng,
) -> Result<(), GenerateError> {
    // Candidates: (room, object, surface, weight), in a fixed order.
    let mut candidates = Vec::new();
    for (r, ctx) in rooms.iter().enumerate() {
        if only_scene.is_some_and(|s| s != scenes[r]) {
            continue;
        }
        for (i, p) in ctx.placed.iter().enumerate() {
            let n = p.template.surfaces.len();
            if n == 0 || furniture_kind_is_small(p.template.class) {
                continue;
            }
            let w = rule
                .map(|rule| rule.weight(&scenes[r], p.template.class))
                .unwrap_or(0.0);
            for s in 0..n {
                candidates.push((r, i, s, w / n as f32));
            }
        }
    }
    if let (Some(scene), true) = (only_scene, candidates.is_empty()) {
        return Err(GenerateError::NoSupportInScene {
            target: target.to_string(),
            scene: scene.to_string(),
        });
    }
    // The most likely support first, so that one set aside as out of reach does not
    // make the next one the most likely.
    if avoid.most_likely {
        drop_most_likely(&mut candidates, rooms);
    }
    // The supports out of reach last: only when nothing else can take it.
    let (mut candidates, mut out_of_reach): (Vec<_>, Vec<_>) = candidates
        .into_iter()
        .partition(|c| !avoid.supports.contains(&(c.0, c.1)));
    if !candidates.iter().any(|c| c.3 > 0.0) {
        candidates.append(&mut out_of_reach);
    }
    let any_positive = candidates.iter().any(|c| c.3 > 0.0);
    if !any_positive && only_scene.is_some() {
        // Pinned against the table's odds: any support of those rooms will do.
        for c in &mut candidates {
            c.3 = 1.0;
        }
    } else if !any_positive {
        tracing::warn!(
            "no support in this building has a positive weight for `{target}` in the placement table; placing it on any support"
        );
        for c in &mut candidates {
            c.3 = 1.0;
        }
    }
    let template = furniture::build(target, rng, &SizeHint::default())
        .ok_or_else(|| GenerateError::MissingClass(target.to_string()))?;
    if place_weighted(rooms, candidates, &template, rng)
        || place_weighted(rooms, out_of_reach, &template, rng)
    {
        return Ok(());
    }
    if let Some(scene) = only_scene {
        // Every surface of the pinned rooms is taken (a bathroom's sink rim under towels
        // and bottles): clear some clutter off them, last placed first, and try again.
        for (r, ctx) in rooms.iter_mut().enumerate() {
            if scenes[r] != scene {
                continue;
            }
            let clutter: Vec<usize> = (0..ctx.placed.len())
                .rev()
                .filter(|&i| {
                    matches!(
                        ctx.placed[i].template.class,
                        "bottle" | "books" | "box" | "plant" | "towel"
                    )
                })
                .collect();
            for i in clutter {
                let Some(support) = ctx.placed[i].on else {
                    continue;
                };
                if !ctx.remove_small(i) {
                    continue;
                }
                let support = if support > i { support - 1 } else { support };
                let surfaces = ctx.placed[support].template.surfaces.len();
                for s in 0..surfaces {
                    if ctx.place_on(support, s, template.clone(), 24).is_some() {
                        tracing::debug!("cleared clutter off a {scene} support for `{target}`");
                        return Ok(());
                    }
                }
            }
        }
        return Err(GenerateError::NoSupportInScene {
            target: target.to_string(),
            scene: scene.to_string(),
        });
    }
    Err(GenerateError::NoSupportFor(target.to_string()))
}

/// Things too small to carry a target themselves (a key dish is the exception: it exists
/// to carry keys).
fn furniture_kind_is_small(class: &str) -> bool {
    matches!(class, "books" | "box" | "laptop" | "keyboard")
}
