//! The JSON of `garvey batch --json` (and `--report DIR`'s `summary.json`), and the merge
//! of shards' JSON back into the JSON of one run.
//!
//! Beside the figures, the JSON carries what the batch *was* (`run`: the suite, all of its
//! seeds, the episode settings and the baseline planners) and which shard it is (`shard`,
//! null for a whole batch). A merge checks that every file is a shard of the same batch,
//! that no seed is in two files and that every seed is in one, then recomputes every
//! figure from the episodes with [`BatchSummary::from_results`], so merged shards print
//! exactly what one run prints. Only wall time differs: a merge reports the longest
//! shard's (the shards ran side by side).

use crate::episode::{EpisodeResult, EpisodeSpec};
use crate::metrics::ratio;
use crate::shard::Shard;
use crate::suite::BatchSummary;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use std::collections::BTreeMap;

/// What a batch ran: two shards of one batch have the same.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BatchIdentity {
    /// The suite's name.
    pub suite: String,
    /// Every seed of the batch, all shards together, in the suite's order.
    pub seeds: Vec<u64>,
    /// The episode of the first seed: building, target, budget and plugins.
    pub episode: EpisodeSpec,
    /// The baseline planners (`--compare`), in the order given; none, one or several.
    /// Files of older garveys name one or none (`"exhaustive"`, `null`).
    #[serde(deserialize_with = "one_or_many")]
    pub compare: Vec<String>,
}

/// `null`, one name or a list of names.
fn one_or_many<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<String>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Names {
        One(String),
        Many(Vec<String>),
    }
    Ok(match Option::<Names>::deserialize(d)? {
        None => Vec::new(),
        Some(Names::One(n)) => vec![n],
        Some(Names::Many(v)) => v,
    })
}

/// One batch, whole, a shard of one, or merged shards.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchRun {
    /// What was run.
    pub identity: BatchIdentity,
    /// Which shard this is; `None` for a whole batch (merged ones included).
    pub shard: Option<Shard>,
    /// The planner's figures.
    pub main: BatchSummary,
    /// Each baseline's figures, on the same seeds, in `identity.compare`'s order.
    pub compare: Vec<BatchSummary>,
}

/// Why shards could not be merged; each names the file at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MergeError {
    /// No file given.
    #[error("nothing to merge: give the JSON files of the shards")]
    Nothing,
    /// Not the JSON of `garvey batch --json`.
    #[error("{file}: not the JSON of `garvey batch --json` (or of an older garvey): {why}")]
    NotABatch {
        /// The file.
        file: String,
        /// What is missing or malformed.
        why: String,
    },
    /// A shard of another batch.
    #[error("{file}: a shard of another batch than {first}: its {field} is {theirs}, not {ours}")]
    OtherBatch {
        /// The file.
        file: String,
        /// The first file, whose batch the others must share.
        first: String,
        /// What differs.
        field: String,
        /// In `file`.
        theirs: String,
        /// In `first`.
        ours: String,
    },
    /// A seed run twice.
    #[error("{file}: seed {seed} is also in {other}; each shard's file is merged once")]
    Overlap {
        /// The file.
        file: String,
        /// The earlier file with the seed.
        other: String,
        /// The seed.
        seed: u64,
    },
    /// A seed the batch does not have.
    #[error("{file}: seed {seed} is not one of the batch's seeds")]
    Foreign {
        /// The file.
        file: String,
        /// The seed.
        seed: u64,
    },
    /// Shards missing.
    #[error(
        "{missing} of the batch's {total} seeds are in no file (seeds {seeds}): a shard is missing"
    )]
    Missing {
        /// How many seeds.
        missing: usize,
        /// Of how many.
        total: usize,
        /// The first few, in words.
        seeds: String,
    },
}

/// The summary's own figures, as the JSON names them.
fn figures(s: &BatchSummary) -> serde_json::Map<String, Value> {
    let v = json!({
        "planner": s.planner,
        "episodes": s.episodes,
        "success_rate": s.success_rate,
        "spl": s.spl,
        "time_spl": s.time_spl,
        "mean_path_m": s.mean_path_m,
        "mean_time_s": s.mean_time_s,
        "p50_time_s": s.p50_time_s,
        "p90_time_s": s.p90_time_s,
        "collisions": s.collisions,
        "invalid": s.invalid,
        "wall_s": s.wall_s,
        "failed": s.failed,
    });
    match v {
        Value::Object(m) => m,
        _ => unreachable!("a JSON object"),
    }
}

/// The planner's figures against the baseline's: ratios, and differences where a ratio
/// of two scores in 0..1 says less than their gap.
pub fn against(main: &BatchSummary, base: &BatchSummary) -> Value {
    json!({
        "ratios": {
            "success_rate": ratio(main.success_rate, base.success_rate),
            "spl": ratio(main.spl, base.spl),
            "time_spl": ratio(main.time_spl, base.time_spl),
            "mean_path_m": ratio(main.mean_path_m, base.mean_path_m),
            "mean_time_s": ratio(main.mean_time_s, base.mean_time_s),
            "p50_time_s": ratio(main.p50_time_s, base.p50_time_s),
            "p90_time_s": ratio(main.p90_time_s, base.p90_time_s),
        },
        "differences": {
            "success_rate": main.success_rate - base.success_rate,
            "spl": main.spl - base.spl,
            "time_spl": main.time_spl - base.time_spl,
        },
    })
}

impl BatchRun {
    /// The JSON `garvey batch --json` prints.
    pub fn to_json(&self) -> Value {
        let m = &self.main;
        let mut v = Value::Object(figures(m));
        v["suite"] = json!(m.suite);
        v["viewpoint"] = json!(m.viewpoint);
        v["perception"] = json!(m.perception);
        v["map"] = json!(m.map.describe());
        v["target"] = json!(m.target);
        v["percentiles"] =
            json!("p50_time_s and p90_time_s: of the found episodes, interpolated between ranks");
        v["results"] = json!(m.results);
        v["run"] = json!(self.identity);
        v["shard"] = json!(self.shard);
        let baselines: Vec<Value> = self
            .compare
            .iter()
            .map(|b| {
                let mut c = Value::Object(figures(b));
                let vs = against(m, b);
                c["ratios"] = vs["ratios"].clone();
                c["differences"] = vs["differences"].clone();
                c["results"] = json!(b.results);
                c
            })
            .collect();
        // `compare` is the first baseline without its episodes, for scripts that read one.
        if let Some(first) = baselines.first() {
            let mut c = first.clone();
            if let Value::Object(m) = &mut c {
                m.remove("results");
            }
            v["compare"] = c;
            v["baselines"] = Value::Array(baselines);
        }
        v
    }

    /// Reads back the JSON of a batch or shard; `file` names it in errors.
    pub fn from_json(file: &str, v: &Value) -> Result<Self, MergeError> {
        let bad = |why: String| MergeError::NotABatch {
            file: file.into(),
            why,
        };
        let field = |v: &Value, key: &str| -> Result<Value, MergeError> {
            v.get(key)
                .cloned()
                .ok_or_else(|| bad(format!("no `{key}`")))
        };
        let identity: BatchIdentity =
            serde_json::from_value(field(v, "run")?).map_err(|e| bad(format!("`run`: {e}")))?;
        let shard: Option<Shard> =
            serde_json::from_value(field(v, "shard")?).map_err(|e| bad(format!("`shard`: {e}")))?;
        let summary = |v: &Value, spec: &EpisodeSpec| -> Result<BatchSummary, MergeError> {
            let results: Vec<EpisodeResult> = serde_json::from_value(field(v, "results")?)
                .map_err(|e| bad(format!("`results`: {e}")))?;
            let wall_s = field(v, "wall_s")?.as_f64().unwrap_or(0.0);
            Ok(BatchSummary::from_results(
                &identity.suite,
                spec,
                results,
                wall_s,
            ))
        };
        let main = summary(v, &identity.episode)?;
        // Older files hold their one baseline, episodes and all, under `compare`.
        let baselines = match v.get("baselines") {
            Some(Value::Array(b)) => b.clone(),
            Some(_) => return Err(bad("`baselines` is not a list".into())),
            None if identity.compare.is_empty() => Vec::new(),
            None => vec![field(v, "compare")?],
        };
        if baselines.len() != identity.compare.len() {
            return Err(bad(format!(
                "{} baselines for the {} planners `run.compare` names",
                baselines.len(),
                identity.compare.len()
            )));
        }
        let compare = identity
            .compare
            .iter()
            .zip(&baselines)
            .map(|(planner, b)| {
                let spec = EpisodeSpec {
                    planner: planner.clone(),
                    ..identity.episode.clone()
                };
                summary(b, &spec)
            })
            .collect::<Result<_, _>>()?;
        Ok(Self {
            identity,
            shard,
            main,
            compare,
        })
    }
}

/// The first field in which `b` is of another batch than `a`: name and both values.
fn difference(a: &BatchIdentity, b: &BatchIdentity) -> Option<(String, String, String)> {
    let (ea, eb) = (&a.episode, &b.episode);
    let name = |c: &[String]| {
        if c.is_empty() {
            "none".to_string()
        } else {
            c.join(", ")
        }
    };
    let seeds = |i: &BatchIdentity| match (i.seeds.first(), i.seeds.last()) {
        (Some(f), Some(l)) => format!("{} seeds, {f} to {l}", i.seeds.len()),
        _ => "no seeds".into(),
    };
    let checks = [
        ("suite", a.suite.clone(), b.suite.clone()),
        ("planner", ea.planner.clone(), eb.planner.clone()),
        ("compare planner", name(&a.compare), name(&b.compare)),
        ("perception", ea.perception.clone(), eb.perception.clone()),
        ("viewpoint", ea.viewpoint.clone(), eb.viewpoint.clone()),
        ("scene", ea.scene.clone(), eb.scene.clone()),
        ("map", ea.map.name().to_string(), eb.map.name().to_string()),
        (
            "placement",
            ea.placement.name().into(),
            eb.placement.name().into(),
        ),
        ("start", ea.start.name().into(), eb.start.name().into()),
        ("target", ea.target.clone(), eb.target.clone()),
        ("budget_s", ea.budget_s.to_string(), eb.budget_s.to_string()),
    ];
    for (field, ours, theirs) in checks {
        if ours != theirs {
            return Some((field.into(), theirs, ours));
        }
    }
    if a.seeds != b.seeds {
        return Some(("seed list".into(), seeds(b), seeds(a)));
    }
    (a != b).then(|| {
        let show = |i: &BatchIdentity| serde_json::to_string(&i.episode).unwrap_or_default();
        ("episode settings".into(), show(b), show(a))
    })
}

/// Merges the shards' JSON, each with its file name, into the batch one run would have
/// given (wall time aside).
pub fn merge(files: &[(String, Value)]) -> Result<BatchRun, MergeError> {
    let (first_file, _) = files.first().ok_or(MergeError::Nothing)?;
    let runs: Vec<BatchRun> = files
        .iter()
        .map(|(f, v)| BatchRun::from_json(f, v))
        .collect::<Result<_, _>>()?;
    let identity = runs[0].identity.clone();
    let mut owner: BTreeMap<u64, &str> = BTreeMap::new();
    for ((file, _), run) in files.iter().zip(&runs) {
        if let Some((field, theirs, ours)) = difference(&identity, &run.identity) {
            return Err(MergeError::OtherBatch {
                file: file.clone(),
                first: first_file.clone(),
                field,
                theirs,
                ours,
            });
        }
        for r in &run.main.results {
            if !identity.seeds.contains(&r.seed) {
                return Err(MergeError::Foreign {
                    file: file.clone(),
                    seed: r.seed,
                });
            }
            if let Some(other) = owner.insert(r.seed, file) {
                return Err(MergeError::Overlap {
                    file: file.clone(),
                    other: other.into(),
                    seed: r.seed,
                });
            }
        }
    }
    let missing: Vec<String> = identity
        .seeds
        .iter()
        .filter(|s| !owner.contains_key(s))
        .map(u64::to_string)
        .collect();
    if !missing.is_empty() {
        let mut seeds = missing
            .iter()
            .take(8)
            .cloned()
            .collect::<Vec<_>>()
            .join(", ");
        if missing.len() > 8 {
            seeds.push_str(", ...");
        }
        return Err(MergeError::Missing {
            missing: missing.len(),
            total: identity.seeds.len(),
            seeds,
        });
    }
    type Pick<'a> = &'a dyn Fn(&BatchRun) -> Option<&BatchSummary>;
    let wall_s = |pick: Pick| {
        runs.iter()
            .filter_map(|r| pick(r).map(|s| s.wall_s))
            .fold(0.0, f64::max)
    };
    let together = |pick: Pick, spec: &EpisodeSpec| {
        let mut results: Vec<EpisodeResult> = runs
            .iter()
            .filter_map(pick)
            .flat_map(|s| s.results.iter().cloned())
            .collect();
        let order: BTreeMap<u64, usize> = identity
            .seeds
            .iter()
            .enumerate()
            .map(|(k, &s)| (s, k))
            .collect();
        results.sort_by_key(|r| order[&r.seed]);
        BatchSummary::from_results(&identity.suite, spec, results, wall_s(pick))
    };
    let main = together(&|r| Some(&r.main), &identity.episode);
    let compare = identity
        .compare
        .iter()
        .enumerate()
        .map(|(k, planner)| {
            let spec = EpisodeSpec {
                planner: planner.clone(),
                ..identity.episode.clone()
            };
            together(&|r| r.compare.get(k), &spec)
        })
        .collect();
    Ok(BatchRun {
        identity,
        shard: None,
        main,
        compare,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use garvey_core::mission::BuildingKind;

    fn spec(planner: &str) -> EpisodeSpec {
        EpisodeSpec {
            building: BuildingKind::Apartment,
            seed: 1,
            target: "keys".into(),
            budget_s: 120.0,
            planner: planner.into(),
            perception: "oracle".into(),
            viewpoint: "nbv".into(),
            scene: "oracle".into(),
            world: "sim".into(),
            map: Default::default(),
            map_defects: None,
            camera: None,
            placement: Default::default(),
            start: Default::default(),
        }
    }

    /// Seed `s`'s episode: found after 10·s seconds, seed 3 not run, seed 5 out of time.
    fn episode(s: u64, slower: f64) -> EpisodeResult {
        if s == 3 {
            return EpisodeResult::invalid(s, "no pose".into(), 0.1);
        }
        let success = s != 5;
        EpisodeResult {
            seed: s,
            success,
            outcome: if success {
                "found"
            } else {
                "not found: budget"
            }
            .into(),
            time_s: if success {
                10.0 * s as f64 * slower
            } else {
                120.0
            },
            path_m: 3.0 * s as f64,
            collisions: 0,
            shortest_path_m: Some(2.0),
            spl: if success { 0.5 } else { 0.0 },
            valid: true,
            wall_s: 0.5,
            error: None,
            target_source: None,
            shortest_time_s: Some(2.0 / 0.7),
            time_spl: if success { 0.3 / s as f64 } else { 0.0 },
        }
    }

    /// The batch over `seeds` of a suite whose seeds are 1..=6, or shard `shard` of it.
    fn batch(shard: Option<Shard>) -> BatchRun {
        let all: Vec<u64> = (1..=6).collect();
        let seeds = shard.map_or(all.clone(), |s| s.seeds(&all));
        let run = |planner: &str, slower: f64| {
            let results = seeds.iter().map(|&s| episode(s, slower)).collect();
            BatchSummary::from_results("six", &spec(planner), results, 2.0)
        };
        BatchRun {
            identity: BatchIdentity {
                suite: "six".into(),
                seeds: all,
                episode: spec("indirect"),
                compare: vec!["exhaustive".into(), "frontier".into()],
            },
            shard,
            main: run("indirect", 1.0),
            compare: vec![run("exhaustive", 2.0), run("frontier", 4.0)],
        }
    }

    fn shard(index: usize, count: usize) -> (String, Value) {
        (
            format!("s{index}.json"),
            batch(Some(Shard { index, count })).to_json(),
        )
    }

    /// `v` without its wall times.
    fn timeless(mut v: Value) -> Value {
        match &mut v {
            Value::Object(m) => {
                m.remove("wall_s");
                for x in m.values_mut() {
                    *x = timeless(x.take());
                }
            }
            Value::Array(a) => {
                for x in a.iter_mut() {
                    *x = timeless(x.take());
                }
            }
            _ => {}
        }
        v
    }

    #[test]
    fn merged_shards_give_the_json_of_one_run() {
        let whole = batch(None);
        let merged = merge(&[shard(2, 3), shard(1, 3), shard(3, 3)]).unwrap();
        assert_eq!(timeless(merged.to_json()), timeless(whole.to_json()));
        assert_eq!(merged.main.results, whole.main.results);
        let j = whole.to_json();
        assert_eq!(j["episodes"], 5);
        assert_eq!(j["p50_time_s"], 30.0);
        assert_eq!(j["shard"], Value::Null);
        let d = &j["compare"]["differences"];
        assert_eq!(d["spl"], 0.0);
        assert_eq!(j["compare"]["ratios"]["mean_time_s"], 0.5);
        assert_eq!(j["compare"]["ratios"]["p90_time_s"], 0.5);
        // Every baseline, each with its own ratios; `compare` is the first.
        assert_eq!(j["baselines"][0]["planner"], "exhaustive");
        assert_eq!(j["baselines"][1]["planner"], "frontier");
        assert_eq!(j["baselines"][1]["ratios"]["mean_time_s"], 0.25);
        assert!(j["compare"].get("results").is_none());
        // A whole batch's JSON merges into itself.
        let again = merge(&[("whole.json".into(), j.clone())]).unwrap();
        assert_eq!(timeless(again.to_json()), timeless(j));
    }

    #[test]
    fn a_file_of_an_older_garvey_with_one_baseline_under_compare_is_read() {
        let mut run = batch(None);
        run.identity.compare.truncate(1);
        run.compare.truncate(1);
        let mut old = run.to_json();
        let first = old["baselines"][0].clone();
        old["compare"] = first;
        old["run"]["compare"] = json!("exhaustive");
        if let Value::Object(m) = &mut old {
            m.remove("baselines");
        }
        let back = BatchRun::from_json("old.json", &old).unwrap();
        assert_eq!(back.identity.compare, vec!["exhaustive".to_string()]);
        assert_eq!(back.compare[0].results, run.compare[0].results);
        old["run"]["compare"] = Value::Null;
        let none = BatchRun::from_json("old.json", &old).unwrap();
        assert!(none.compare.is_empty());
    }

    #[test]
    fn shards_of_other_batches_or_seeds_twice_are_refused_by_file() {
        let e = merge(&[shard(1, 2), shard(1, 2)]).unwrap_err().to_string();
        assert!(e.starts_with("s1.json: seed 1 is also in s1.json"), "{e}");
        let e = merge(&[shard(1, 2)]).unwrap_err().to_string();
        assert!(
            e.contains("3 of the batch's 6 seeds") && e.contains("2, 4, 6"),
            "{e}"
        );
        let mut other = shard(2, 2);
        other.0 = "other.json".into();
        other.1["run"]["episode"]["planner"] = json!("random");
        let e = merge(&[shard(1, 2), other.clone()])
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("other.json: a shard of another batch than s1.json: its planner is random, not indirect"),
            "{e}"
        );
        other.1["run"]["episode"]["planner"] = json!("indirect");
        other.1["run"]["suite"] = json!("seven");
        let e = merge(&[shard(1, 2), other.clone()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("its suite is seven, not six"), "{e}");
        other.1["run"]["suite"] = json!("six");
        other.1["run"]["seeds"] = json!([1, 2, 3, 4, 5, 6, 7]);
        let e = merge(&[shard(1, 2), other.clone()])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("seed list is 7 seeds, 1 to 7, not 6 seeds"),
            "{e}"
        );
        let e = merge(&[("plain.json".into(), json!({"spl": 0.5}))])
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("plain.json: not the JSON") && e.contains("`run`"),
            "{e}"
        );
        assert_eq!(merge(&[]), Err(MergeError::Nothing));
    }
}
