//! The one embedded font of every picture garvey-mission draws (maps and time plots):
//! DejaVu Sans (`assets/fonts/`, license beside it), so drawing needs nothing installed.

use plotters::style::{FontStyle, register_font};
use std::sync::OnceLock;

/// DejaVu Sans (license in `assets/fonts/DejaVuSans-LICENSE.txt`).
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// The family it is registered as: plotters' default, so chart captions and axis labels
/// that name no font use it too.
pub(crate) const FONT_NAME: &str = "sans-serif";

/// Registers the font with plotters on the first call; whether that worked.
pub(crate) fn register_font_once() -> bool {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    *REGISTERED.get_or_init(|| register_font(FONT_NAME, FontStyle::Normal, FONT).is_ok())
}
