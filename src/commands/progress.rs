//! What long commands share: a progress bar on a terminal (hidden under `--json` or when
//! stderr is not a terminal) and the worker pool of `--jobs`.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

/// A bar of `len` steps drawn with `template` (indicatif's syntax), or a hidden one.
pub fn bar(len: u64, template: &str, json: bool) -> ProgressBar {
    if json || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template(template) {
        b.set_style(style.progress_chars("=> "));
    }
    b
}

/// The pool of `--jobs N` threads (default: one per core); 0 is bad input.
#[cfg(feature = "sim")]
pub fn worker_pool(jobs: Option<usize>) -> Result<rayon::ThreadPool, crate::exit::CliError> {
    use anyhow::Context;
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = jobs {
        if n == 0 {
            return Err(anyhow::anyhow!("--jobs must be at least 1").into());
        }
        pool = pool.num_threads(n);
    }
    Ok(pool.build().context("starting the worker threads")?)
}
