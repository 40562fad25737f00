//! `lscd shapes`: the 13 multisphere shapes of the paper with their exact geometry and inertia.

use super::print_report;
use lsc_daemon::error::CommandError;
use lsc_engine::scene::paper::{PAPER_DIAMETER, paper_shapes};
use lsc_engine::shape::ShapeTemplate;
use lsc_shared::scene::{Layout, Material};
use std::fmt;

/// One shape in the listing, at the paper's diameter and density.
#[derive(serde::Serialize)]
struct ShapeRow {
    /// Length over subsphere diameter.
    aspect_ratio: f64,
    /// Touching or overlapping subspheres.
    layout: Layout,
    /// Number of subspheres.
    subspheres: usize,
    /// Subsphere diameter, m.
    subsphere_diameter: f64,
    /// Centre-to-centre spacing, m.
    spacing: f64,
    /// End-to-end length, m.
    length: f64,
    /// Exact union volume, m³.
    volume: f64,
    /// Principal moments of inertia at the paper's density, kg m².
    principal_moments: [f64; 3],
}

/// The listing: JSON as a list of rows, text as a table.
#[derive(serde::Serialize)]
#[serde(transparent)]
struct ShapeTable(Vec<ShapeRow>);

impl fmt::Display for ShapeTable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{:>5} {:>12} {:>4} {:>14} {:>12} {:>11} {:>13}  principal moments (kg m², ρ = {} kg/m³)",
            "AR",
            "layout",
            "n",
            "d_sub (m)",
            "spacing (m)",
            "length (m)",
            "volume (m³)",
            Material::default().density
        )?;
        for s in &self.0 {
            let i = s.principal_moments;
            writeln!(
                f,
                "{:>5} {:>12} {:>4} {:>14.6e} {:>12.6e} {:>11.6e} {:>13.6e}  [{:.4e}, {:.4e}, {:.4e}]",
                s.aspect_ratio,
                s.layout.as_str(),
                s.subspheres,
                s.subsphere_diameter,
                s.spacing,
                s.length,
                s.volume,
                i[0],
                i[1],
                i[2]
            )?;
        }
        Ok(())
    }
}

/// `lscd shapes`.
pub fn shapes(json: bool) -> Result<(), CommandError> {
    let density = Material::default().density;
    let rows = paper_shapes()
        .into_iter()
        .map(|spec| {
            let s = ShapeTemplate::new(spec, PAPER_DIAMETER)
                .map_err(|e| CommandError::failed(e.to_string()))?;
            Ok(ShapeRow {
                aspect_ratio: s.aspect_ratio,
                layout: s.layout,
                subspheres: s.subspheres,
                subsphere_diameter: s.subsphere_diameter,
                spacing: s.spacing,
                length: s.length,
                volume: s.volume,
                principal_moments: s.principal_moments(density),
            })
        })
        .collect::<Result<Vec<_>, CommandError>>()?;
    print_report(json, &ShapeTable(rows))
}
