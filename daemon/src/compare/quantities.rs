//! What `lscd compare` compares: the band readings of the report, one [`Row`] each, and the
//! profiles across and up the cell, one [`ProfilePair`] each, every value read replica by
//! replica ([`Side::estimate`]).

use super::{Side, Word, z_of};
use crate::report::findings::readings::{
    friction_mean_ratio, friction_slope, normal_stress, theta_profile,
};
use crate::report::input::{MIN_BULK_PACKING_FRACTION, RunResult};
use crate::stats::Estimate;
use serde::Serialize;

/// Names of the three heights.
pub const HEIGHT_NAMES: [&str; 3] = ["low", "middle", "top"];

/// The three z rows at which the band and v_x(y) are compared: of the rows where both sides
/// have a band fit (erf centre and width), the lowest, the highest, and the one nearest to
/// halfway between them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Heights {
    /// Row indices (low, middle, top).
    pub rows: [usize; 3],
    /// Their centres z, m.
    pub z: [f64; 3],
}

/// The rows of `side` with a band fit (finite centre, positive width in the merged profile).
fn fitted_rows(side: &Side) -> Vec<bool> {
    let r = &side.result;
    let (Some(centre), Some(width)) = (
        r.z_profiles.get("band_centre"),
        r.z_profiles.get("band_width"),
    ) else {
        return Vec::new();
    };
    (0..r.nz())
        .map(|k| centre.at(k).is_finite() && width.at(k).is_finite() && width.at(k) > 0.0)
        .collect()
}

/// [`Heights`] of the two sides (None when no row has a band fit on both).
pub fn heights(a: &Side, b: &Side) -> Option<Heights> {
    let (fa, fb) = (fitted_rows(a), fitted_rows(b));
    let common: Vec<usize> = (0..fa.len().min(fb.len()))
        .filter(|&k| fa[k] && fb[k])
        .collect();
    let z = a.result.z_centres();
    let (&low, &top) = (common.first()?, common.last()?);
    let half = 0.5 * (z[low] + z[top]);
    let middle = common
        .iter()
        .copied()
        .min_by(|&p, &q| (z[p] - half).abs().total_cmp(&(z[q] - half).abs()))?;
    Some(Heights {
        rows: [low, middle, top],
        z: [z[low], z[middle], z[top]],
    })
}

/// One side's value of a row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SideValue {
    /// Mean over the replicas, in the row's unit.
    pub value: f64,
    /// s/√K (None with one replica).
    pub standard_error: Option<f64>,
    /// Replicas K that gave the value.
    pub replicas: usize,
}

/// One quantity on both sides.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// What it is (`N2, whole band`).
    pub quantity: String,
    /// SI unit (`1` for a number).
    pub unit: &'static str,
    /// Side A (None when A lacks it).
    pub a: Option<SideValue>,
    /// Side B.
    pub b: Option<SideValue>,
    /// A − B.
    pub difference: Option<f64>,
    /// √(SE_A² + SE_B²).
    pub combined_error: Option<f64>,
    /// (A − B)/combined error (±∞ written as null, with the word `differ`).
    pub z: Option<f64>,
    /// The verdict on the difference.
    pub word: Word,
    /// Why a row cannot be decided.
    pub note: String,
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

fn side_value(e: &Estimate) -> SideValue {
    SideValue {
        value: e.value,
        standard_error: finite(e.standard_error),
        replicas: if e.dof.is_finite() {
            e.dof as usize + 1
        } else {
            1
        },
    }
}

/// Why the estimates `ea`, `eb` of the sides give no z (empty when they do).
fn undecidable(a: &Side, ea: Option<&Estimate>, b: &Side, eb: Option<&Estimate>) -> String {
    let mut why = Vec::new();
    for (side, e) in [(a, ea), (b, eb)] {
        match e {
            None => why.push(format!("{} lacks it", side.label)),
            Some(e) if !e.standard_error.is_finite() => why.push(format!(
                "{} has {} replica (no error between fillings)",
                side.label,
                side_value(e).replicas
            )),
            Some(_) => {}
        }
    }
    why.join("; ")
}

/// The row of `statistic` read off both sides.
fn row(
    quantity: impl Into<String>,
    unit: &'static str,
    a: &Side,
    b: &Side,
    statistic: impl Fn(&RunResult) -> Option<f64>,
) -> Row {
    let (ea, eb) = (a.estimate(&statistic), b.estimate(&statistic));
    let difference = ea.zip(eb).map(|(x, y)| x.value - y.value);
    let combined = ea
        .zip(eb)
        .map(|(x, y)| x.standard_error.hypot(y.standard_error))
        .and_then(finite);
    let z = difference
        .zip(combined)
        .map(|(d, c)| z_of(d, c))
        .unwrap_or(f64::NAN);
    Row {
        quantity: quantity.into(),
        unit,
        a: ea.as_ref().map(side_value),
        b: eb.as_ref().map(side_value),
        difference,
        combined_error: combined,
        z: finite(z),
        word: Word::of_z(z),
        note: undecidable(a, ea.as_ref(), b, eb.as_ref()),
    }
}

fn scalar(name: &'static str) -> impl Fn(&RunResult) -> Option<f64> {
    move |r| r.scalar(name).map(|s| s.value)
}

fn z_profile_at(name: &'static str, row: usize) -> impl Fn(&RunResult) -> Option<f64> {
    move |r| r.z_profiles.get(name).and_then(|p| finite(p.at(row)))
}

/// True when either side is of rods (θx is defined).
fn has_rods(a: &Side, b: &Side) -> bool {
    !(a.result.grain.is_sphere() && b.result.grain.is_sphere())
}

/// Every row: the band stresses and friction, N1–N3 over the whole band and above the floor
/// layers, φ in and outside the band, θx (rods), the surface depression, and the band's
/// centre and width at the three heights.
pub fn rows(a: &Side, b: &Side, heights: Option<&Heights>) -> Vec<Row> {
    let mut rows = vec![
        row("τ, band", "Pa", a, b, scalar("shear_stress_band")),
        row("P, band", "Pa", a, b, scalar("pressure_band")),
        row("μ, slope of τ(P) over the band cells", "1", a, b, |r| {
            friction_slope(r).map(|x| x.value)
        }),
        row("μ, band mean of τ/P", "1", a, b, |r| {
            friction_mean_ratio(r).map(|x| x.value)
        }),
    ];
    for above in [false, true] {
        for (n, name) in [("n1", "N1"), ("n2", "N2"), ("n3", "N3")] {
            let quantity = if above {
                format!("{name}, band above 2 d_p")
            } else {
                format!("{name}, whole band")
            };
            rows.push(row(quantity, "Pa", a, b, move |r| {
                if above && r.wall_sphere_diameter.is_none() {
                    return None;
                }
                normal_stress(r, n, above).map(|x| x.value)
            }));
        }
    }
    rows.push(row("φ, band", "1", a, b, scalar("packing_fraction_band")));
    rows.push(row(
        "φ, outside the band",
        "1",
        a,
        b,
        scalar("packing_fraction_outside_band"),
    ));
    rows.push(row("φ, band − outside", "1", a, b, |r| {
        Some(
            r.scalar("packing_fraction_band")?.value
                - r.scalar("packing_fraction_outside_band")?.value,
        )
    }));
    if has_rods(a, b) {
        rows.push(row("θx, band (min of θx(y))", "rad", a, b, |r| {
            theta_profile(r).map(|t| t.band.value)
        }));
        rows.push(row("θx, outside (plateau of θx(y))", "rad", a, b, |r| {
            theta_profile(r).map(|t| t.outside.value)
        }));
    }
    rows.push(row(
        "surface depression at the band",
        "m",
        a,
        b,
        scalar("surface_depression_band"),
    ));
    if let Some(h) = heights {
        for (name, what) in [
            ("band_centre", "band centre"),
            ("band_width", "band width W"),
        ] {
            for (k, &iz) in h.rows.iter().enumerate() {
                rows.push(row(
                    format!(
                        "{what} at z = {} mm ({})",
                        crate::report::findings::sig(h.z[k] * 1e3),
                        HEIGHT_NAMES[k]
                    ),
                    "m",
                    a,
                    b,
                    z_profile_at(name, iz),
                ));
            }
        }
    }
    rows
}

/// The χ²-like summary of a profile's differences bin by bin.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProfileSummary {
    /// Bins n with a value and an error on both sides.
    pub bins: usize,
    /// Σ z_i² / n (None without bins).
    pub mean_square_z: Option<f64>,
    /// √(Σ z_i² / n), the profile's word is read off it like a z.
    pub rms_z: Option<f64>,
    /// Largest |z_i|.
    pub max_abs_z: Option<f64>,
    /// Abscissa of the largest |z_i|, m.
    pub max_at: Option<f64>,
    /// agree (RMS z < 2), differ (≥ 3), unclear, not decidable (no bins).
    pub word: Word,
    /// Why no bin has errors, or which bins only one side has.
    pub note: String,
}

/// One profile on both sides, bin by bin.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProfilePair {
    /// What it is (`v_x(y) at z = 12.8 mm (low)`).
    pub quantity: String,
    /// SI unit of the values.
    pub unit: &'static str,
    /// `y` or `z`.
    pub abscissa: &'static str,
    /// Bin centres, m.
    pub x: Vec<f64>,
    /// Side A per bin (None where it has no value).
    pub a: Vec<Option<Estimate>>,
    /// Side B per bin.
    pub b: Vec<Option<Estimate>>,
    /// The summary.
    pub summary: ProfileSummary,
}

fn summarise(
    a: &Side,
    b: &Side,
    x: &[f64],
    ea: &[Option<Estimate>],
    eb: &[Option<Estimate>],
) -> ProfileSummary {
    let mut zs: Vec<(f64, f64)> = Vec::new();
    let (mut only_a, mut only_b, mut without_error) = (0, 0, 0);
    for k in 0..x.len() {
        match (&ea[k], &eb[k]) {
            (Some(p), Some(q)) => {
                let z = z_of(p.value - q.value, p.standard_error.hypot(q.standard_error));
                if z.is_nan() {
                    without_error += 1;
                } else {
                    zs.push((z, x[k]));
                }
            }
            (Some(_), None) => only_a += 1,
            (None, Some(_)) => only_b += 1,
            (None, None) => {}
        }
    }
    let mut note = Vec::new();
    if zs.is_empty() {
        let first = |e: &[Option<Estimate>]| e.iter().flatten().next().copied();
        let why = undecidable(a, first(ea).as_ref(), b, first(eb).as_ref());
        note.push(if why.is_empty() {
            "no bin with a value on both sides".to_string()
        } else {
            why
        });
    } else if without_error > 0 {
        note.push(format!("{without_error} bin(s) without an error left out"));
    }
    for (count, side) in [(only_a, a), (only_b, b)] {
        if count > 0 {
            note.push(format!("{count} bin(s) only {} has", side.label));
        }
    }
    let n = zs.len();
    let mean_square = (n > 0).then(|| zs.iter().map(|(z, _)| z * z).sum::<f64>() / n as f64);
    let max = zs
        .iter()
        .copied()
        .max_by(|p, q| p.0.abs().total_cmp(&q.0.abs()));
    let rms = mean_square.map(f64::sqrt);
    ProfileSummary {
        bins: n,
        mean_square_z: mean_square,
        rms_z: rms,
        max_abs_z: max.map(|m| m.0.abs()),
        max_at: max.map(|m| m.1),
        word: Word::of_z(rms.unwrap_or(f64::NAN)),
        note: note.join("; "),
    }
}

/// The profile of `statistic(run, bin)` over bins at `x` on both sides.
fn profile(
    quantity: impl Into<String>,
    unit: &'static str,
    abscissa: &'static str,
    x: Vec<f64>,
    a: &Side,
    b: &Side,
    statistic: impl Fn(&RunResult, usize) -> Option<f64>,
) -> ProfilePair {
    let read = |side: &Side| -> Vec<Option<Estimate>> {
        (0..x.len())
            .map(|k| side.estimate(|r| statistic(r, k).and_then(finite)))
            .collect()
    };
    let (ea, eb) = (read(a), read(b));
    let summary = summarise(a, b, &x, &ea, &eb);
    ProfilePair {
        quantity: quantity.into(),
        unit,
        abscissa,
        x,
        a: ea,
        b: eb,
        summary,
    }
}

/// Cell `(iy, iz)` of field `name` when the cell is bulk (φ ≥ [`MIN_BULK_PACKING_FRACTION`]).
fn bulk_cell(r: &RunResult, name: &str, iy: usize, iz: usize) -> Option<f64> {
    let c = iz * r.ny() + iy;
    let phi = r.cell("packing_fraction")?.at(c);
    (phi >= MIN_BULK_PACKING_FRACTION)
        .then(|| r.cell(name).map(|f| f.at(c)))
        .flatten()
}

/// Every profile: v_x(y) at the three heights, φ(y) (the mean over the bulk cells of each
/// column), θx(y) (rods), h(y), and the band's centre and width against z.
pub fn profiles(a: &Side, b: &Side, heights: Option<&Heights>) -> Vec<ProfilePair> {
    let y = a.result.y_centres();
    let z = a.result.z_centres();
    let mut out = Vec::new();
    if let Some(h) = heights {
        for (k, &iz) in h.rows.iter().enumerate() {
            out.push(profile(
                format!(
                    "v_x(y) at z = {} mm ({})",
                    crate::report::findings::sig(h.z[k] * 1e3),
                    HEIGHT_NAMES[k]
                ),
                "m/s",
                "y",
                y.clone(),
                a,
                b,
                move |r, iy| bulk_cell(r, "velocity_x", iy, iz),
            ));
        }
    }
    out.push(profile(
        "φ(y), mean over the bulk cells of each column",
        "1",
        "y",
        y.clone(),
        a,
        b,
        |r, iy| {
            let values: Vec<f64> = (0..r.nz())
                .filter_map(|iz| bulk_cell(r, "packing_fraction", iy, iz))
                .collect();
            (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64)
        },
    ));
    if has_rods(a, b) {
        out.push(profile("θx(y)", "rad", "y", y.clone(), a, b, |r, iy| {
            r.y_profiles.get("theta_x_profile").map(|p| p.at(iy))
        }));
    }
    out.push(profile(
        "h(y), surface height",
        "m",
        "y",
        y,
        a,
        b,
        |r, iy| r.y_profiles.get("surface_height").map(|p| p.at(iy)),
    ));
    for (name, what) in [
        ("band_centre", "band centre(z)"),
        ("band_width", "band width W(z)"),
    ] {
        out.push(profile(what, "m", "z", z.clone(), a, b, move |r, iz| {
            r.z_profiles.get(name).map(|p| p.at(iz))
        }));
    }
    out
}
