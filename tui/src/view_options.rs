//! The options of the interactive views (`--fps`, `--mono`, `--quiet`), taken by `lsc attach`,
//! `lsc demo` and `lsc replay` (before or after the subcommand) and read by the event loop.

use clap::Args;

/// Options of the interactive client (attach, demo, replay; not of `ctl` and `list`).
#[derive(Debug, Clone, Default, Args)]
pub struct ViewOptions {
    /// Most screen redraws per second (0.5 to 10, default 10; lower it on a slow link).
    #[arg(long, value_name = "FPS")]
    pub fps: Option<f64>,
    /// Monochrome glyph ramps even when the terminal has colour (also: NO_COLOR, TERM=dumb).
    #[arg(long)]
    pub mono: bool,
    /// No terminal bell when a run finishes, halts on the guard or loses its recording.
    #[arg(long)]
    pub quiet: bool,
}

/// Redraws per second without `--fps`.
pub const DEFAULT_FPS: f64 = 10.0;

impl ViewOptions {
    /// Check the options: the error names the option, the value and what is allowed.
    pub fn check(&self) -> Result<(), String> {
        let fps = self.fps();
        if !(fps.is_finite() && (0.5..=10.0).contains(&fps)) {
            return Err(format!(
                "--fps = {fps}: allowed a number of frames per second from 0.5 to 10"
            ));
        }
        Ok(())
    }

    /// Redraws per second.
    pub fn fps(&self) -> f64 {
        self.fps.unwrap_or(DEFAULT_FPS)
    }

    /// These options where given, else those given before the subcommand (`lsc --mono demo`).
    pub fn or(&self, before: &ViewOptions) -> ViewOptions {
        ViewOptions {
            fps: self.fps.or(before.fps),
            mono: self.mono || before.mono,
            quiet: self.quiet || before.quiet,
        }
    }
}
