//! `garvey sim ...`: the simulator's subcommands (render a frame, draw a map, export a
//! dataset). Each variant is a thin shell in its own module.

use crate::Cli;
use crate::exit::CliError;

/// Arguments of `garvey sim`.
#[derive(clap::Args, Debug)]
pub struct SimArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: SimCommand,
}

/// The `garvey sim` subcommands.
#[derive(clap::Subcommand, Debug)]
pub enum SimCommand {
    /// Render one camera frame of a generated building: RGB, colour-mapped depth and the
    /// ground-truth 2D boxes side by side in one PNG.
    Render(super::sim_render::RenderArgs),
    /// Export rendered frames and their ground truth as a SUN RGB-D-layout dataset
    /// (calib, depth, image, label_dimension, scene, splits by building).
    Export(super::sim_export::ExportArgs),
    /// Export close looks at support surfaces, with the visible boxes of the search
    /// targets and the distractors around them: the target detector's training data.
    ExportTargets(super::sim_export_targets::ExportTargetsArgs),
    /// Draw a generated building's floor plan (walls, doorways, furniture, room classes,
    /// targets) as a PNG.
    Map(super::sim_map::MapArgs),
}

/// Runs `garvey sim ...`.
pub fn run(args: &SimArgs, cli: &Cli) -> Result<(), CliError> {
    match &args.command {
        SimCommand::Render(a) => super::sim_render::run(a, cli),
        SimCommand::Export(a) => super::sim_export::run(a, cli),
        SimCommand::ExportTargets(a) => super::sim_export_targets::run(a, cli),
        SimCommand::Map(a) => super::sim_map::run(a, cli),
    }
}
