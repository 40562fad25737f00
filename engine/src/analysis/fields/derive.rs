//! Fields derived from (time-averaged) primary sums: velocity, strain rate, stress and its
//! invariants, friction, viscosity, inertial number, normal stress differences, alignment, and
//! the shear band with its averages and geometry.

use super::sample::{Particles, sphere_volume};
use super::{CoarseGrainer, Field, SYMMETRIC};
use crate::analysis::band::{fit_erf, surface_height};
use crate::analysis::grid::Grid;
use crate::physics::{BodySet, SphereState};
use serde::Serialize;
use std::f64::consts::PI;

/// Constants the derived fields need.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DeriveSettings {
    /// Particle diameter d_p in the inertial number, m (volume-equivalent for multisphere bodies).
    pub particle_diameter: f64,
    /// Particle (material) density ρ_p in the inertial number, kg/m³.
    pub particle_density: f64,
    /// Band cells have γ̇ above this fraction of the row maximum γ̇_max(z) (paper: 0.8).
    pub band_strain_rate_fraction: f64,
    /// Cells with a packing fraction below this are not bulk: they neither set γ̇_max(z) nor join
    /// the band or the outside-band averages (keeps the dilute surface layer out), 1.
    pub bulk_min_packing_fraction: f64,
}

impl DeriveSettings {
    /// Default band settings (fraction 0.8, bulk φ ≥ 0.3) with d_p and ρ_p of the mobile
    /// particles: ρ_p = mass / volume of the mobile spheres, d_p the mean over particles of the
    /// diameter of free spheres and the volume-equivalent diameter `(6 m_b / (π ρ_p))^(1/3)` of
    /// rigid bodies. NaN when there is no mobile particle.
    pub fn for_particles(state: &SphereState, bodies: &BodySet) -> Self {
        let particles = Particles::new(state, bodies);
        let (mut mass, mut volume) = (0.0, 0.0);
        for i in 0..particles.spheres {
            if !state.kinematic[i] {
                mass += state.mass[i];
                volume += sphere_volume(state.radius[i]);
            }
        }
        let density = if volume > 0.0 {
            mass / volume
        } else {
            f64::NAN
        };
        let (mut count, mut diameters) = (0usize, 0.0);
        for i in 0..particles.spheres {
            if !state.kinematic[i] && particles.body(i).is_none() {
                count += 1;
                diameters += 2.0 * state.radius[i];
            }
        }
        if let Some(set) = particles.bodies {
            for &m in &set.mass {
                count += 1;
                diameters += (6.0 * m / (PI * density)).cbrt();
            }
        }
        Self {
            particle_diameter: if count > 0 {
                diameters / count as f64
            } else {
                f64::NAN
            },
            particle_density: density,
            band_strain_rate_fraction: 0.8,
            bulk_min_packing_fraction: lsc_shared::fields::BULK_MIN_PACKING_FRACTION,
        }
    }
}

/// One derived field over the grid cells (index `iz * ny + iy`) or over y (profiles).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NamedValues {
    /// Name, e.g. `stress_xz`.
    pub name: &'static str,
    /// SI unit, `1` for dimensionless.
    pub unit: &'static str,
    /// One value per cell (or per y cell for a profile).
    pub values: Vec<f64>,
}

/// One derived scalar (a headline number).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NamedScalar {
    /// Name, e.g. `friction_coefficient_band`.
    pub name: &'static str,
    /// SI unit.
    pub unit: &'static str,
    /// Value.
    pub value: f64,
}

/// Derived fields of one set of primary values.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Derived {
    /// Fields over the cells.
    pub cell_fields: Vec<NamedValues>,
    /// Profiles over the y cells (one value per column).
    pub y_profiles: Vec<NamedValues>,
    /// Profiles over the z cells (one value per row).
    pub z_profiles: Vec<NamedValues>,
    /// Headline scalars.
    pub scalars: Vec<NamedScalar>,
}

impl Derived {
    /// The cell field called `name`.
    pub fn cell_field(&self, name: &str) -> Option<&[f64]> {
        self.cell_fields
            .iter()
            .find(|f| f.name == name)
            .map(|f| &f.values[..])
    }

    /// The y profile called `name`.
    pub fn y_profile(&self, name: &str) -> Option<&[f64]> {
        self.y_profiles
            .iter()
            .find(|f| f.name == name)
            .map(|f| &f.values[..])
    }

    /// The z profile called `name`.
    pub fn z_profile(&self, name: &str) -> Option<&[f64]> {
        self.z_profiles
            .iter()
            .find(|f| f.name == name)
            .map(|f| &f.values[..])
    }

    /// The scalar called `name`.
    pub fn scalar(&self, name: &str) -> Option<f64> {
        self.scalars
            .iter()
            .find(|s| s.name == name)
            .map(|s| s.value)
    }
}

impl CoarseGrainer {
    /// The derived fields of primary values `values` (one sample's, or a time average of
    /// samples of this coarse-grainer). Returns an empty result if `values` has the wrong length.
    pub fn derive(&self, values: &[f64], settings: &DeriveSettings) -> Derived {
        let mut out = Derived::default();
        let l = &self.layout;
        if values.len() != l.len {
            return out;
        }
        let sel = self.selection;
        let cells = l.cells;
        let component = |start: Option<usize>, n: usize, k: usize| l.component(values, start, n, k);
        let mut push = |name: &'static str, unit: &'static str, v: Vec<f64>| {
            out.cell_fields.push(NamedValues {
                name,
                unit,
                values: v,
            })
        };

        let phi = component(l.volume, 1, 0);
        if let Some(phi) = &phi {
            push("packing_fraction", "1", phi.clone());
        }
        let rho = component(l.mass, 1, 0);
        if let Some(rho) = &rho {
            push("mass_density", "kg/m^3", rho.clone());
        }
        let mut velocity: Option<[Vec<f64>; 3]> = None;
        if let (Some(rho), Some(_)) = (&rho, l.momentum) {
            let v = [0, 1, 2].map(|a| {
                let mom = component(l.momentum, 3, a).unwrap_or_default();
                rho.iter()
                    .zip(&mom)
                    .map(|(&m, &p)| if m > 0.0 { p / m } else { f64::NAN })
                    .collect::<Vec<f64>>()
            });
            for (a, name) in ["velocity_x", "velocity_y", "velocity_z"]
                .into_iter()
                .enumerate()
            {
                push(name, "m/s", v[a].clone());
            }
            velocity = Some(v);
        }
        let strain_rate = match (&velocity, sel.contains(Field::StrainRate)) {
            (Some(v), true) => {
                let g = strain_rate(&self.grid, &v[0]);
                push("strain_rate", "1/s", g.clone());
                Some(g)
            }
            _ => None,
        };
        let kinetic: Option<Vec<Vec<f64>>> = (0..6)
            .map(|k| component(l.kinetic, 6, k))
            .collect::<Option<_>>();
        if let Some(kin) = &kinetic {
            for (k, name) in KINETIC_NAMES.into_iter().enumerate() {
                push(name, "Pa", kin[k].clone());
            }
        }
        let contact: Option<Vec<Vec<f64>>> = (0..9)
            .map(|k| component(l.contact, 9, k))
            .collect::<Option<_>>();
        if let Some(con) = &contact {
            for (k, c) in con.iter().enumerate() {
                push(CONTACT_NAMES[k], "Pa", c.clone());
            }
        }
        // Total stress, component (a, b) at 3a + b.
        let stress: Option<Vec<Vec<f64>>> = match (&kinetic, &contact, sel.contains(Field::Stress))
        {
            (Some(kin), Some(con), true) => Some(
                (0..9)
                    .map(|k| {
                        let (a, b) = (k / 3, k % 3);
                        let s = SYMMETRIC
                            .iter()
                            .position(|&(p, q)| (p, q) == (a.min(b), a.max(b)))
                            .unwrap_or(0);
                        con[k].iter().zip(&kin[s]).map(|(c, k)| c + k).collect()
                    })
                    .collect(),
            ),
            _ => None,
        };
        if let Some(st) = &stress {
            for (k, s) in st.iter().enumerate() {
                push(STRESS_NAMES[k], "Pa", s.clone());
            }
        }
        let map = |f: &dyn Fn(usize) -> f64| (0..cells).map(f).collect::<Vec<f64>>();
        let mut shear = None;
        let mut pressure = None;
        if let Some(st) = &stress {
            let s = |a: usize, b: usize, c: usize| st[3 * a + b][c];
            if sel.contains(Field::ShearStress) {
                let t = map(&|c| s(0, 1, c).hypot(s(0, 2, c)));
                push("shear_stress", "Pa", t.clone());
                shear = Some(t);
            }
            if sel.contains(Field::Pressure) {
                let p = map(&|c| (s(0, 0, c) + s(1, 1, c) + s(2, 2, c)) / 3.0);
                push("pressure", "Pa", p.clone());
                pressure = Some(p);
            }
            if sel.contains(Field::NormalStressDifferences) {
                push("n1", "Pa", map(&|c| s(0, 0, c) - s(1, 1, c)));
                push("n2", "Pa", map(&|c| s(1, 1, c) - s(2, 2, c)));
                push("n3", "Pa", map(&|c| s(2, 2, c) - s(0, 0, c)));
            }
        }
        if let (Some(t), Some(p), true) =
            (&shear, &pressure, sel.contains(Field::FrictionCoefficient))
        {
            push(
                "friction_coefficient",
                "1",
                map(&|c| if p[c] > 0.0 { t[c] / p[c] } else { f64::NAN }),
            );
        }
        if let (Some(t), Some(g), true) = (&shear, &strain_rate, sel.contains(Field::Viscosity)) {
            push(
                "viscosity",
                "Pa s",
                map(&|c| if g[c] > 0.0 { t[c] / g[c] } else { f64::NAN }),
            );
        }
        if let (Some(p), Some(g), true) =
            (&pressure, &strain_rate, sel.contains(Field::InertialNumber))
        {
            let (d, rho_p) = (settings.particle_diameter, settings.particle_density);
            push(
                "inertial_number",
                "1",
                map(&|c| {
                    if p[c] > 0.0 {
                        g[c] * d / (p[c] / rho_p).sqrt()
                    } else {
                        f64::NAN
                    }
                }),
            );
        }
        if let Some(o) = l.orientation {
            let theta_sum = &values[o..o + cells];
            let count = &values[o + cells..o + 2 * cells];
            push(
                "theta_x",
                "rad",
                map(&|c| {
                    if count[c] > 0.0 {
                        theta_sum[c] / count[c]
                    } else {
                        f64::NAN
                    }
                }),
            );
            let (ny, nz) = (self.grid.ny(), self.grid.nz());
            let profile = (0..ny)
                .map(|iy| {
                    let (mut s, mut n) = (0.0, 0.0);
                    for iz in 0..nz {
                        let c = self.grid.index(iy, iz);
                        s += theta_sum[c];
                        n += count[c];
                    }
                    if n > 0.0 { s / n } else { f64::NAN }
                })
                .collect();
            out.y_profiles.push(NamedValues {
                name: "theta_x_profile",
                unit: "rad",
                values: profile,
            });
            let (total, n) = (values[o + 2 * cells], values[o + 2 * cells + 1]);
            out.scalars.push(NamedScalar {
                name: "theta_x_mean",
                unit: "rad",
                value: if n > 0.0 { total / n } else { f64::NAN },
            });
        }
        if let (Some(g), Some(phi), true) = (&strain_rate, &phi, sel.contains(Field::ShearBand)) {
            let band = band_mask(&self.grid, g, phi, settings);
            out.cell_fields.push(NamedValues {
                name: "shear_band",
                unit: "1",
                values: band.iter().map(|&b| if b { 1.0 } else { 0.0 }).collect(),
            });
            let bulk: Vec<bool> = phi
                .iter()
                .map(|&f| f >= settings.bulk_min_packing_fraction)
                .collect();
            let mut band_scalars = Vec::new();
            for f in &out.cell_fields {
                if let Some(name) = band_average_name(f.name) {
                    band_scalars.push(NamedScalar {
                        name,
                        unit: f.unit,
                        value: masked_mean(&f.values, |c| band[c]),
                    });
                }
            }
            band_scalars.push(NamedScalar {
                name: "packing_fraction_outside_band",
                unit: "1",
                value: masked_mean(phi, |c| bulk[c] && !band[c]),
            });
            band_scalars.push(NamedScalar {
                name: "band_cell_fraction",
                unit: "1",
                value: {
                    let n_bulk = bulk.iter().filter(|b| **b).count();
                    let n_band = band.iter().filter(|b| **b).count();
                    if n_bulk > 0 {
                        n_band as f64 / n_bulk as f64
                    } else {
                        f64::NAN
                    }
                },
            });
            if let Some(o) = l.orientation {
                // Body-weighted θx inside and outside the band.
                let (theta_sum, count) = (&values[o..o + cells], &values[o + cells..o + 2 * cells]);
                let weighted = |inside: bool| {
                    let (mut s, mut n) = (0.0, 0.0);
                    for c in 0..cells {
                        if band[c] == inside && (inside || bulk[c]) {
                            s += theta_sum[c];
                            n += count[c];
                        }
                    }
                    if n > 0.0 { s / n } else { f64::NAN }
                };
                band_scalars.push(NamedScalar {
                    name: "theta_x_band",
                    unit: "rad",
                    value: weighted(true),
                });
                band_scalars.push(NamedScalar {
                    name: "theta_x_outside_band",
                    unit: "rad",
                    value: weighted(false),
                });
            }
            out.scalars.extend(band_scalars);
            if let Some(v) = &velocity {
                self.band_geometry(&mut out, &v[0], phi, &band, &bulk, settings);
            }
        }
        out
    }

    /// Band centre and width per row from erf fits of v_x(y) over the bulk cells, the surface
    /// height h(y) (where φ falls to half the mean bulk φ) and the depth of the surface
    /// depression at the band: the mean h of the columns whose top bulk cell is outside the band
    /// minus h at the band centre of the highest row with a fit.
    fn band_geometry(
        &self,
        out: &mut Derived,
        vx: &[f64],
        phi: &[f64],
        band: &[bool],
        bulk: &[bool],
        settings: &DeriveSettings,
    ) {
        let g = &self.grid;
        let (ny, nz) = (g.ny(), g.nz());
        let (yc, zc) = (g.y_centres(), g.z_centres());
        let mut centre = vec![f64::NAN; nz];
        let mut width = vec![f64::NAN; nz];
        for iz in 0..nz {
            let points: Vec<(f64, f64)> = (0..ny)
                .map(|iy| (iy, g.index(iy, iz)))
                .filter(|&(_, c)| bulk[c])
                .map(|(iy, c)| (yc[iy], vx[c]))
                .collect();
            if let Some(fit) = fit_erf(&points) {
                centre[iz] = fit.centre;
                width[iz] = fit.width;
            }
        }
        out.z_profiles.push(NamedValues {
            name: "band_centre",
            unit: "m",
            values: centre.clone(),
        });
        out.z_profiles.push(NamedValues {
            name: "band_width",
            unit: "m",
            values: width,
        });
        let bulk_phi = masked_mean(phi, |c| bulk[c]);
        let level = 0.5 * bulk_phi.max(settings.bulk_min_packing_fraction);
        let mut heights = vec![f64::NAN; ny];
        let mut outside = (0.0, 0usize);
        for (iy, h) in heights.iter_mut().enumerate() {
            let column: Vec<f64> = (0..nz).map(|iz| phi[g.index(iy, iz)]).collect();
            if let Some(top) = surface_height(&zc, &column, level) {
                *h = top;
                let top_bulk = (0..nz).rev().map(|iz| g.index(iy, iz)).find(|&c| bulk[c]);
                if top_bulk.is_some_and(|c| !band[c]) {
                    outside.0 += top;
                    outside.1 += 1;
                }
            }
        }
        // h at the band centre where the band meets the surface.
        let at_band = centre
            .iter()
            .rev()
            .find(|c| c.is_finite())
            .and_then(|&y| g.locate(y, zc[0]))
            .map(|cell| heights[g.cell(cell).0]);
        let depression = match at_band {
            Some(h) if outside.1 > 0 => outside.0 / outside.1 as f64 - h,
            _ => f64::NAN,
        };
        out.y_profiles.push(NamedValues {
            name: "surface_height",
            unit: "m",
            values: heights,
        });
        out.scalars.push(NamedScalar {
            name: "surface_depression_band",
            unit: "m",
            value: depression,
        });
    }
}

const KINETIC_NAMES: [&str; 6] = [
    "kinetic_stress_xx",
    "kinetic_stress_yy",
    "kinetic_stress_zz",
    "kinetic_stress_xy",
    "kinetic_stress_xz",
    "kinetic_stress_yz",
];

const CONTACT_NAMES: [&str; 9] = [
    "contact_stress_xx",
    "contact_stress_xy",
    "contact_stress_xz",
    "contact_stress_yx",
    "contact_stress_yy",
    "contact_stress_yz",
    "contact_stress_zx",
    "contact_stress_zy",
    "contact_stress_zz",
];

const STRESS_NAMES: [&str; 9] = [
    "stress_xx",
    "stress_xy",
    "stress_xz",
    "stress_yx",
    "stress_yy",
    "stress_yz",
    "stress_zx",
    "stress_zy",
    "stress_zz",
];

/// Name of the band average of a cell field, for the fields the paper reports over band cells.
fn band_average_name(field: &str) -> Option<&'static str> {
    Some(match field {
        "packing_fraction" => "packing_fraction_band",
        "shear_stress" => "shear_stress_band",
        "pressure" => "pressure_band",
        "friction_coefficient" => "friction_coefficient_band",
        "viscosity" => "viscosity_band",
        "inertial_number" => "inertial_number_band",
        "n1" => "n1_band",
        "n2" => "n2_band",
        "n3" => "n3_band",
        "strain_rate" => "strain_rate_band",
        _ => return None,
    })
}

/// Mean of the finite values of the cells where `keep` holds; NaN if there is none.
fn masked_mean(values: &[f64], keep: impl Fn(usize) -> bool) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for (c, &v) in values.iter().enumerate() {
        if keep(c) && v.is_finite() {
            s += v;
            n += 1;
        }
    }
    if n > 0 { s / n as f64 } else { f64::NAN }
}

/// Band cells: bulk cells (φ ≥ the bulk minimum) whose γ̇ exceeds the band fraction of the
/// largest bulk γ̇ of their row (constant z).
fn band_mask(grid: &Grid, strain_rate: &[f64], phi: &[f64], s: &DeriveSettings) -> Vec<bool> {
    let (ny, nz) = (grid.ny(), grid.nz());
    let mut band = vec![false; grid.len()];
    let bulk = |c: usize| phi[c] >= s.bulk_min_packing_fraction && strain_rate[c].is_finite();
    for iz in 0..nz {
        let row = (0..ny).map(|iy| grid.index(iy, iz));
        let max = row
            .clone()
            .filter(|&c| bulk(c))
            .map(|c| strain_rate[c])
            .fold(0.0, f64::max);
        if max > 0.0 {
            for c in row {
                band[c] = bulk(c) && strain_rate[c] > s.band_strain_rate_fraction * max;
            }
        }
    }
    band
}

/// γ̇ = ½ √((∂_y v_x)² + (∂_z v_x)²) on the cell centres (see the module documentation for the
/// finite differences).
fn strain_rate(grid: &Grid, vx: &[f64]) -> Vec<f64> {
    let (ny, nz) = (grid.ny(), grid.nz());
    let yc = grid.y_centres();
    let zc = grid.z_centres();
    let period = grid.y_period();
    let mut out = vec![f64::NAN; grid.len()];
    for iz in 0..nz {
        for iy in 0..ny {
            let c = grid.index(iy, iz);
            if !vx[c].is_finite() {
                continue;
            }
            // Neighbours along y (wrapping if periodic) with their signed distance.
            let y_neighbour = |step: isize| -> Option<(f64, f64)> {
                let j = iy as isize + step;
                let (j, shift) = if j < 0 {
                    if !grid.y_periodic {
                        return None;
                    }
                    (j + ny as isize, -period)
                } else if j >= ny as isize {
                    if !grid.y_periodic {
                        return None;
                    }
                    (j - ny as isize, period)
                } else {
                    (j, 0.0)
                };
                let j = j as usize;
                let v = vx[grid.index(j, iz)];
                (v.is_finite() && j != iy).then(|| (yc[j] + shift - yc[iy], v))
            };
            let z_neighbour = |step: isize| -> Option<(f64, f64)> {
                let k = iz as isize + step;
                if k < 0 || k >= nz as isize {
                    return None;
                }
                let k = k as usize;
                let v = vx[grid.index(iy, k)];
                v.is_finite().then(|| (zc[k] - zc[iz], v))
            };
            let dy = if ny > 1 {
                derivative(vx[c], y_neighbour(-1), y_neighbour(1))
            } else {
                0.0
            };
            let dz = if nz > 1 {
                derivative(vx[c], z_neighbour(-1), z_neighbour(1))
            } else {
                0.0
            };
            out[c] = 0.5 * dy.hypot(dz);
        }
    }
    out
}

/// Derivative at a point of value `centre` from neighbours (signed distance, value): central
/// when both exist, one-sided when one does, NaN when none does.
fn derivative(centre: f64, below: Option<(f64, f64)>, above: Option<(f64, f64)>) -> f64 {
    match (below, above) {
        (Some((hb, vb)), Some((ha, va))) => (va - vb) / (ha - hb),
        (Some((hb, vb)), None) => (centre - vb) / -hb,
        (None, Some((ha, va))) => (va - centre) / ha,
        (None, None) => f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::grid::GridSpec;
    use crate::analysis::{FieldSelection, SamplingOptions};

    fn grid(ny: usize, nz: usize, y_periodic: bool) -> Grid {
        GridSpec {
            x_length: 1.0,
            y_range: [0.0, ny as f64 * 0.1],
            z_range: [0.0, nz as f64 * 0.1],
            cell_size: [0.1, 0.1],
            y_periodic,
        }
        .build()
        .unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn strain_rate_of_a_linear_shear_is_exact_and_handles_gaps() {
        // v_x = a y + b z on a 5 × 5 grid: γ̇ = ½ √(a² + b²) everywhere (central and one-sided
        // differences are exact for a linear field).
        let g = grid(5, 5, false);
        let (a, b) = (3.0, -4.0);
        let (yc, zc) = (g.y_centres(), g.z_centres());
        let mut vx: Vec<f64> = (0..g.len())
            .map(|c| {
                let (iy, iz) = g.cell(c);
                a * yc[iy] + b * zc[iz]
            })
            .collect();
        let rate = strain_rate(&g, &vx);
        for r in &rate {
            assert!((r - 2.5).abs() < 1e-12, "{r}");
        }
        // An empty cell (no mass) gets NaN and its neighbours switch to one-sided differences.
        let hole = g.index(2, 2);
        vx[hole] = f64::NAN;
        let rate = strain_rate(&g, &vx);
        assert!(rate[hole].is_nan());
        for (c, r) in rate.iter().enumerate() {
            if c != hole {
                assert!((r - 2.5).abs() < 1e-12, "cell {c}: {r}");
            }
        }
        // An isolated cell has no derivative.
        let g1 = grid(3, 1, false);
        let rate = strain_rate(&g1, &[f64::NAN, 1.0, f64::NAN]);
        assert!(rate[1].is_nan());
        // A single column: only ∂_z counts.
        let col = grid(1, 3, false);
        let rate = strain_rate(&col, &[0.0, 0.2, 0.4]);
        assert!(rate.iter().all(|r| (r - 1.0).abs() < 1e-12), "{rate:?}");
    }

    #[test]
    fn periodic_strain_rate_wraps_around() {
        // v_x = sin(2π y / L) sampled on a periodic grid: the central difference across the
        // periodic edge matches the interior formula.
        let g = grid(8, 1, true);
        let l = g.y_period();
        let yc = g.y_centres();
        let vx: Vec<f64> = yc.iter().map(|y| (2.0 * PI * y / l).sin()).collect();
        let rate = strain_rate(&g, &vx);
        let h = 0.1;
        for (iy, r) in rate.iter().enumerate() {
            let exact = 0.5
                * ((2.0 * PI * (yc[iy] + h) / l).sin() - (2.0 * PI * (yc[iy] - h) / l).sin()).abs()
                / (2.0 * h);
            assert!((r - exact).abs() < 1e-12, "{iy}: {r} vs {exact}");
        }
    }

    #[test]
    fn derived_stress_quantities_follow_their_definitions() {
        // One cell, contact stress only set by hand through a sample's values.
        let g = grid(1, 1, false);
        let grainer = CoarseGrainer::new(g, FieldSelection::all(), SamplingOptions::default());
        let l = grainer.layout;
        let mut values = vec![0.0; l.len];
        let sigma = [[5.0, 1.0, 2.0], [1.0, 4.0, 0.5], [2.0, 0.5, 3.0]];
        let contact = l.contact.unwrap_or(0);
        for a in 0..3 {
            for b in 0..3 {
                values[contact + 3 * a + b] = sigma[a][b];
            }
        }
        values[l.mass.unwrap_or(0)] = 500.0;
        values[l.volume.unwrap_or(0)] = 0.6;
        let settings = DeriveSettings {
            particle_diameter: 0.01,
            particle_density: 1000.0,
            band_strain_rate_fraction: 0.8,
            bulk_min_packing_fraction: 0.3,
        };
        let d = grainer.derive(&values, &settings);
        let get = |n: &str| d.cell_field(n).map(|v| v[0]).unwrap_or(f64::NAN);
        let tau = 5f64.sqrt();
        assert!((get("shear_stress") - tau).abs() < 1e-12);
        assert!((get("pressure") - 4.0).abs() < 1e-12);
        assert!((get("friction_coefficient") - tau / 4.0).abs() < 1e-12);
        assert_eq!(get("n1"), 1.0);
        assert_eq!(get("n2"), 1.0);
        assert_eq!(get("n3"), -2.0);
        assert_eq!(get("stress_xz"), 2.0);
        assert_eq!(get("packing_fraction"), 0.6);
        // No velocity gradient on one cell: γ̇ = 0, so η is undefined and I = 0.
        assert_eq!(get("strain_rate"), 0.0);
        assert!(get("viscosity").is_nan());
        assert_eq!(get("inertial_number"), 0.0);
        // Wrong length: nothing, no panic.
        assert!(
            grainer
                .derive(&values[1..], &settings)
                .cell_fields
                .is_empty()
        );
    }
}
