//! Heat maps: the colour ramp and its levels, and the compaction of a heat map's SVG.

use plotters::prelude::RGBColor;

/// Viridis-like colour ramp at t ∈ [0, 1].
pub fn ramp(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let k = (t.floor() as usize).min(STOPS.len() - 2);
    let f = t - k as f64;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    let mix = |u: f64, v: f64| (u + f * (v - u)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Colour levels of the heat maps (adjacent cells of one level are merged into one rectangle,
/// which keeps the SVG small).
pub const HEAT_LEVELS: usize = 16;
/// The SVG with its opaque filled rectangles (the heat-map cells, one `<rect>` line each as
/// plotters writes them) gathered into one `<path>` per fill colour, placed where the first
/// rectangle of that colour was: a heat map of a few thousand cells shrinks about sixfold.
/// White rectangles (backgrounds) and anything else are left as they are; heat-map cells do not
/// overlap, and moving a cell earlier never puts it above the lines drawn after it.
pub fn compact_rectangles(svg: &str) -> String {
    fn attribute<'a>(line: &'a str, name: &str) -> Option<&'a str> {
        let key = format!(" {name}=\"");
        let start = line.find(&key)? + key.len();
        let len = line[start..].find('"')?;
        Some(&line[start..start + len])
    }
    // The placeholder of a colour's path: a line starting with NUL, then the fill.
    let mut paths: std::collections::HashMap<String, String> = std::collections::HashMap::new();
    let mut lines: Vec<String> = Vec::new();
    for line in svg.lines() {
        let trimmed = line.trim_start();
        let cell = trimmed.starts_with("<rect ")
            && trimmed.ends_with("/>")
            && attribute(trimmed, "opacity") == Some("1")
            && attribute(trimmed, "stroke") == Some("none");
        let parsed = cell
            .then(|| {
                let fill = attribute(trimmed, "fill")?;
                let number = |n: &str| attribute(trimmed, n)?.parse::<i64>().ok();
                let (x, y, w, h) = (
                    number("x")?,
                    number("y")?,
                    number("width")?,
                    number("height")?,
                );
                (fill != "#FFFFFF").then(|| (fill.to_string(), format!("M{x} {y}h{w}v{h}h-{w}z")))
            })
            .flatten();
        match parsed {
            Some((fill, d)) => {
                if !paths.contains_key(&fill) {
                    lines.push(format!("\u{0}{fill}"));
                }
                paths.entry(fill).or_default().push_str(&d);
            }
            None => lines.push(line.to_string()),
        }
    }
    let mut out = String::with_capacity(svg.len() / 3);
    for line in lines {
        if let Some(fill) = line.strip_prefix('\u{0}') {
            let d = paths.get(fill).map_or("", |d| d.as_str());
            out.push_str(&format!(
                "<path fill=\"{fill}\" stroke=\"none\" d=\"{d}\"/>\n"
            ));
        } else {
            out.push_str(&line);
            out.push('\n');
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_heat_map_cells_gathered_by_colour() {
        let svg = "<svg>\n<rect x=\"0\" y=\"0\" width=\"9\" height=\"9\" opacity=\"1\" fill=\"#FFFFFF\" stroke=\"none\"/>\n\
                   <rect x=\"1\" y=\"2\" width=\"3\" height=\"4\" opacity=\"1\" fill=\"#112233\" stroke=\"none\"/>\n\
                   <line x1=\"0\"/>\n\
                   <rect x=\"5\" y=\"2\" width=\"3\" height=\"4\" opacity=\"1\" fill=\"#112233\" stroke=\"none\"/>\n</svg>";
        let out = compact_rectangles(svg);
        assert!(out.contains("fill=\"#FFFFFF\""), "{out}");
        assert!(
            out.contains("<path fill=\"#112233\" stroke=\"none\" d=\"M1 2h3v4h-3zM5 2h3v4h-3z\"/>"),
            "{out}"
        );
        // The path stands where the first cell of its colour was, before the line.
        assert!(out.find("<path").unwrap_or(usize::MAX) < out.find("<line").unwrap_or(0));
        assert_eq!(out.matches("<rect").count(), 1);
    }
}
