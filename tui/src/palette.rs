//! How values in 0…1 become colours or glyphs: truecolour or 256-colour viridis when the
//! terminal has colour, a glyph ramp under `NO_COLOR`, `TERM=dumb` or `--mono`.

use ratatui::style::Color;

/// Glyphs of the monochrome ramp, lightest first.
pub(crate) const RAMP: [char; 10] = [' ', '.', ':', '-', '=', '+', '*', '#', '%', '@'];

/// Viridis at five stops (sRGB).
const VIRIDIS: [(f64, f64, f64); 5] = [
    (68.0, 1.0, 84.0),
    (59.0, 82.0, 139.0),
    (33.0, 145.0, 140.0),
    (94.0, 201.0, 98.0),
    (253.0, 231.0, 37.0),
];

/// The terminal's colour capability as the views use it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Palette {
    /// 24-bit colour.
    Rgb,
    /// The xterm 256-colour cube.
    Indexed,
    /// No colour: glyph ramps.
    Mono,
}

impl Palette {
    /// From the environment: `NO_COLOR` (any value) or `TERM=dumb` → mono; `COLORTERM`
    /// truecolor/24bit → RGB; else 256 colours. `force_mono` (`--mono`) wins.
    pub fn detect(force_mono: bool) -> Self {
        let var = |k: &str| std::env::var(k).ok();
        Self::from_env(
            force_mono,
            var("NO_COLOR").is_some(),
            var("TERM").as_deref(),
            var("COLORTERM").as_deref(),
        )
    }

    /// [`Palette::detect`] on given values (testable).
    pub(crate) fn from_env(
        force_mono: bool,
        no_color: bool,
        term: Option<&str>,
        colorterm: Option<&str>,
    ) -> Self {
        if force_mono || no_color || matches!(term, Some("dumb") | None) {
            Self::Mono
        } else if matches!(colorterm, Some("truecolor") | Some("24bit")) {
            Self::Rgb
        } else {
            Self::Indexed
        }
    }

    /// True without colour.
    pub(crate) fn is_mono(self) -> bool {
        self == Self::Mono
    }

    /// The colour of `x` in 0…1 (clamped).
    pub fn color(self, x: f64) -> Color {
        let (r, g, b) = viridis(x);
        match self {
            Self::Rgb => Color::Rgb(r, g, b),
            Self::Indexed | Self::Mono => {
                let q = |c: u8| ((f64::from(c) / 255.0) * 5.0).round() as u8;
                Color::Indexed(16 + 36 * q(r) + 6 * q(g) + q(b))
            }
        }
    }

    /// The glyph of `x` in 0…1 (clamped) on the monochrome ramp; never the blank (blank means
    /// "no value").
    pub fn glyph(x: f64) -> char {
        let n = RAMP.len() - 1;
        let i = 1 + ((x.clamp(0.0, 1.0) * (n - 1) as f64).round() as usize);
        RAMP[i.min(n)]
    }
}

fn viridis(x: f64) -> (u8, u8, u8) {
    let x = if x.is_finite() {
        x.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = x * (VIRIDIS.len() - 1) as f64;
    let i = (s.floor() as usize).min(VIRIDIS.len() - 2);
    let f = s - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    (mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn environment_chooses_the_palette() {
        assert_eq!(
            Palette::from_env(false, true, Some("xterm"), None),
            Palette::Mono
        );
        assert_eq!(
            Palette::from_env(false, false, Some("dumb"), None),
            Palette::Mono
        );
        assert_eq!(
            Palette::from_env(false, false, Some("xterm-256color"), Some("truecolor")),
            Palette::Rgb
        );
        assert_eq!(
            Palette::from_env(false, false, Some("screen"), None),
            Palette::Indexed
        );
        assert_eq!(
            Palette::from_env(true, false, Some("xterm"), Some("truecolor")),
            Palette::Mono
        );
    }

    #[test]
    fn ramp_runs_from_light_to_dark_without_the_blank() {
        assert_eq!(Palette::glyph(0.0), '.');
        assert_eq!(Palette::glyph(1.0), '@');
        assert_eq!(Palette::Rgb.color(0.0), Color::Rgb(68, 1, 84));
        assert_eq!(Palette::Rgb.color(1.0), Color::Rgb(253, 231, 37));
    }
}
