//! The laboratory's SVG plots, drawn with `plotters`, for the verification suite and the report:
//! log–log line plots (`log_log`), scatter panels with error bars and fits (`panels`) and heat
//! maps (`heat`), in one palette ([`LINE_COLOURS`]), log axes ticked at decades (`ticks`). What is plotted is the callers'; this is
//! how.

pub mod heat;
pub mod log_log;
pub mod panels;
pub mod ticks;

pub use heat::{HEAT_LEVELS, compact_rectangles, ramp};
pub use log_log::{LogLogLine, log_log_svg};
pub use panels::{Marker, Panel, PlotLine, PlotPoint, PlotSeries, binned, panels_svg};
pub use ticks::{log_tick_label, log_ticks};

/// Line colours of the plot: strong, distinct hues readable on white.
pub const LINE_COLOURS: [(u8, u8, u8); 16] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (90, 90, 90),
    (170, 170, 0),
    (23, 190, 207),
    (0, 0, 128),
    (128, 0, 0),
    (0, 128, 128),
    (200, 0, 200),
    (85, 107, 47),
    (0, 0, 0),
];

/// The error of a figure that `plotters` could not draw.
pub(crate) fn draw_error(e: impl std::fmt::Display) -> String {
    format!("cannot draw the figure: {e}")
}
