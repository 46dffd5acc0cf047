//! The process's one stop request: a signal (SIGINT, SIGTERM, SIGHUP: the handler lives in
//! `garvey-record`, which owns the `ctrlc` dependency) or [`request_stop`] sets it, and
//! every loop, recorder and bridge thread that must stop reads it.
//!
//! It lives in core so that the ROS 2 bridge's I/O thread can force zero velocity the
//! moment a stop is asked for, without waiting for the main loop or depending on the
//! recorder's crate.

use std::sync::atomic::{AtomicBool, Ordering};

static STOP_REQUESTED: AtomicBool = AtomicBool::new(false);

/// True once a stop was asked for (a signal or [`request_stop`]).
pub fn stop_requested() -> bool {
    STOP_REQUESTED.load(Ordering::SeqCst)
}

/// Asks every loop, recorder and bridge to stop; true if a stop had been asked for already.
pub fn request_stop() -> bool {
    STOP_REQUESTED.swap(true, Ordering::SeqCst)
}
