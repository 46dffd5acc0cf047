//! `garvey check FILE`: validate a mission file without running it.

use crate::exit::CliError;
use crate::{Cli, registry};
use garvey_core::mission::Mission;
use garvey_core::taxonomy::Taxonomy;
use std::path::PathBuf;

/// Arguments of `garvey check`.
#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// The mission file to validate.
    pub file: PathBuf,
}

/// Parses and validates; prints "ok" (or JSON) on success.
pub fn run(args: &CheckArgs, cli: &Cli) -> Result<(), CliError> {
    let mission = Mission::load(&args.file)?;
    let taxonomy = match &mission.file.world.taxonomy {
        Some(path) => Taxonomy::load(path)?,
        None => Taxonomy::embedded(),
    };
    mission.validate(&taxonomy, &registry::plugins())?;
    if cli.json {
        println!(
            "{}",
            serde_json::json!({ "ok": true, "file": args.file, "mission": mission.file.mission.name })
        );
    } else {
        println!(
            "{}: ok (mission `{}`)",
            args.file.display(),
            mission.file.mission.name
        );
    }
    Ok(())
}
