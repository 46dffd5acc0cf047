//! `garvey-learn-priors`: counts where the targets lie in generated training worlds and
//! writes the priors asset with its provenance.
//!
//! ```text
//! cargo run --release -p garvey-eval --bin garvey-learn-priors -- \
//!     --first 100000 --count 400 --out assets/priors.toml
//! ```
//! Seeds `first .. first + count` of every building kind are the training split; the
//! evaluation suites use seeds below 100000.

use garvey_core::mission::BuildingKind;
use garvey_core::taxonomy::{ObjectKind, Taxonomy};
use garvey_eval::prior_learning::{self, utc_date_today};
use garvey_search::priors::{PriorCounts, PriorsFile, Provenance};
use garvey_sim::generate::{BuildingSpec, generate};
use rayon::prelude::*;
use std::process::ExitCode;

fn main() -> ExitCode {
    let mut first = 100_000u64;
    let mut count = 400u64;
    let mut out = String::from("assets/priors.toml");
    let mut alpha = 1.0f32;
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    while i < args.len() {
        let val = args.get(i + 1).cloned().unwrap_or_default();
        let bad = |what: &str| {
            eprintln!("error: {what} needs a value; see --help");
            ExitCode::from(2)
        };
        match args[i].as_str() {
            "--first" => match val.parse() {
                Ok(v) => first = v,
                Err(_) => return bad("--first N"),
            },
            "--count" => match val.parse() {
                Ok(v) => count = v,
                Err(_) => return bad("--count N"),
            },
            "--alpha" => match val.parse() {
                Ok(v) => alpha = v,
                Err(_) => return bad("--alpha X"),
            },
            "--out" => out = val,
            "-h" | "--help" => {
                println!(
                    "garvey-learn-priors [--first SEED] [--count N] [--alpha X] [--out FILE]\n\n\
                          Generates N apartments and N offices from seed SEED on (the training split),\n\
                          counts where every target class lies, and writes smoothed priors with their\n\
                          counts and provenance. Defaults: --first 100000 --count 400 --alpha 1 --out assets/priors.toml"
                );
                return ExitCode::SUCCESS;
            }
            other => {
                eprintln!("error: unknown argument `{other}`; see --help");
                return ExitCode::from(2);
            }
        }
        i += 2;
    }
    let taxonomy = Taxonomy::embedded();
    let kinds = [BuildingKind::Apartment, BuildingKind::Office];
    let specs: Vec<BuildingSpec> = kinds
        .iter()
        .flat_map(|k| (first..first + count).map(move |s| BuildingSpec::new(*k, s)))
        .collect();
    let targets: Vec<_> = taxonomy.objects_of_kind(ObjectKind::Target).collect();
    let t0 = std::time::Instant::now();
    let per_world: Vec<Option<Vec<PriorCounts>>> = specs
        .par_iter()
        .map(|spec| match generate(spec, &taxonomy) {
            Ok(w) => Some(
                targets
                    .iter()
                    .map(|t| prior_learning::count(std::slice::from_ref(&w), &taxonomy, *t))
                    .collect(),
            ),
            Err(e) => {
                eprintln!(
                    "warning: {:?} seed {} not generated: {e}",
                    spec.kind, spec.seed
                );
                None
            }
        })
        .collect();
    let worlds = per_world.iter().filter(|w| w.is_some()).count();
    let mut totals = vec![PriorCounts::default(); targets.len()];
    for w in per_world.iter().flatten() {
        for (t, c) in totals.iter_mut().zip(w) {
            prior_learning::merge(t, c);
        }
    }
    let file = PriorsFile {
        provenance: Provenance {
            generator: format!("garvey-learn-priors {}", env!("CARGO_PKG_VERSION")),
            world_generator: "garvey-sim generate() with the embedded placement table".into(),
            split: "train".into(),
            buildings: vec!["apartment".into(), "office".into()],
            seed_ranges: vec![[first, first + count - 1], [first, first + count - 1]],
            worlds: worlds as u32,
            alpha,
            date: utc_date_today(),
            command: format!(
                "cargo run --release -p garvey-eval --bin garvey-learn-priors -- --first {first} --count {count} --alpha {alpha} --out {out}"
            ),
        },
        targets: targets
            .iter()
            .zip(&totals)
            .map(|(t, c)| {
                (
                    taxonomy.object_name(*t).to_string(),
                    prior_learning::to_priors(c, &taxonomy, alpha),
                )
            })
            .collect(),
    };
    for (name, table) in &file.targets {
        if let Err(e) = table.resolve(&taxonomy, name, &out) {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    }
    let header = "# Target priors learned by counting over generated training worlds (garvey-learn-priors).\n\
                  # in_room[c]: P(a room of class c holds the target); scene_given_target[c]: P(the\n\
                  # target's room is of class c); support[c][k]: P(on support k | scene c). `counts` are\n\
                  # the raw numbers; regenerate with the command under [provenance].\n\n";
    if let Err(e) = std::fs::write(&out, format!("{header}{}", file.to_toml_string())) {
        eprintln!("error: {out}: {e}");
        return ExitCode::from(2);
    }
    eprintln!(
        "wrote {out}: {worlds} worlds in {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    ExitCode::SUCCESS
}
