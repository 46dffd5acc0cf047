//! How a command fails: bad input (exit 2), a goal not met (exit 1), or a fault of the
//! robot's process that ended the run (exit 3).

use std::process::ExitCode;

/// A command's failure, with the exit code it maps to.
#[derive(Debug)]
pub enum CliError {
    /// Bad input: a malformed file, unknown name, missing model. Exit 2.
    BadInput(anyhow::Error),
    /// The command ran but its goal was not met (target not found, accuracy too low). Exit 1.
    #[allow(dead_code)] // constructed by the mission and evaluation commands as they land
    GoalFailed(String),
    /// The run ended on a fault of garvey itself (the ROS 2 bridge's I/O thread died).
    /// Exit 3.
    #[cfg_attr(not(feature = "ros2"), allow(dead_code))]
    Fault(String),
}

impl CliError {
    /// Prints the error (as JSON on stdout with `--json`) and returns the exit code.
    pub fn report(&self, json: bool) -> ExitCode {
        let (code, kind, message) = match self {
            CliError::BadInput(e) => (2, "bad_input", format!("{e:#}")),
            CliError::GoalFailed(m) => (1, "goal_failed", m.clone()),
            CliError::Fault(m) => (3, "fault", m.clone()),
        };
        if json {
            println!(
                "{}",
                serde_json::json!({ "ok": false, "error": kind, "message": message })
            );
        }
        eprintln!("error: {message}");
        ExitCode::from(code)
    }
}

impl From<anyhow::Error> for CliError {
    fn from(e: anyhow::Error) -> Self {
        CliError::BadInput(e)
    }
}

impl From<garvey_core::CoreError> for CliError {
    fn from(e: garvey_core::CoreError) -> Self {
        CliError::BadInput(e.into())
    }
}
