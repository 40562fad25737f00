//! The catalogue of published averages: which coarse-grained fields, profiles and headline
//! scalars the daemon sends (live and recorded), in which order, with units and the labels the
//! client shows, and where each sits in a fields slice ([`FieldsLayout`]). Names are those of
//! `lscd run --fields-out`.

#[cfg(feature = "wire")]
use crate::protocol::{FieldsHeader, ProtocolError};

/// What an entry is laid over.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// One value per y–z cell (index `iz * ny + iy`).
    Cells,
    /// One value per y cell.
    AlongY,
    /// One value per z cell.
    AlongZ,
    /// One value.
    Scalar,
}

impl Shape {
    /// The name of the `shape` column of docs/protocol.md: `cells`, `y`, `z` or `scalar`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Cells => "cells",
            Self::AlongY => "y",
            Self::AlongZ => "z",
            Self::Scalar => "scalar",
        }
    }
}

/// One published quantity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Entry {
    /// Name in the daemon's averages (`--fields-out`).
    pub name: &'static str,
    /// Short label for the screen.
    pub label: &'static str,
    /// SI unit (`1` for dimensionless).
    pub unit: &'static str,
    /// Cells, profile or scalar.
    pub shape: Shape,
    /// What it is, in a line (the `meaning` column of docs/protocol.md).
    pub meaning: &'static str,
}

const fn e(
    name: &'static str,
    label: &'static str,
    unit: &'static str,
    shape: Shape,
    meaning: &'static str,
) -> Entry {
    Entry {
        name,
        label,
        unit,
        shape,
        meaning,
    }
}

/// Cells with a lower packing fraction are not bulk (the dilute layer at the surface): the
/// analysis leaves them out of the band and its averages, the client's heat maps out of their
/// colour scale.
pub const BULK_MIN_PACKING_FRACTION: f64 = 0.3;

/// Every published quantity, in slice order (see [`FieldsLayout`]).
pub const CATALOGUE: &[Entry] = &[
    e(
        "packing_fraction",
        "φ",
        "1",
        Shape::Cells,
        "solid volume fraction of the cell (exact union of the subspheres)",
    ),
    e(
        "theta_x",
        "θx",
        "rad",
        Shape::Cells,
        "mean θx of the grains whose centre of mass is in the cell (NaN for spheres)",
    ),
    e(
        "stress_xx",
        "σxx",
        "Pa",
        Shape::Cells,
        "xx component of the stress σ = kinetic + contact, compression positive",
    ),
    e(
        "stress_yy",
        "σyy",
        "Pa",
        Shape::Cells,
        "yy component of the stress, compression positive",
    ),
    e(
        "stress_zz",
        "σzz",
        "Pa",
        Shape::Cells,
        "zz component of the stress, compression positive",
    ),
    e(
        "shear_stress",
        "τ",
        "Pa",
        Shape::Cells,
        "τ = √(σxy² + σxz²)",
    ),
    e(
        "pressure",
        "P",
        "Pa",
        Shape::Cells,
        "P = (σxx + σyy + σzz)/3",
    ),
    e(
        "friction_coefficient",
        "μ",
        "1",
        Shape::Cells,
        "μ = τ/P (NaN where P ≤ 0)",
    ),
    e(
        "strain_rate",
        "γ̇",
        "1/s",
        Shape::Cells,
        "γ̇ = ½√((∂v_x/∂y)² + (∂v_x/∂z)²)",
    ),
    e(
        "velocity_x",
        "v_x",
        "m/s",
        Shape::Cells,
        "mean velocity along the flow direction x",
    ),
    e(
        "viscosity",
        "η",
        "Pa s",
        Shape::Cells,
        "η = τ/γ̇ (NaN where γ̇ = 0)",
    ),
    e(
        "inertial_number",
        "I",
        "1",
        Shape::Cells,
        "I = γ̇ d/√(P/ρ), d and ρ of the grains (NaN where P ≤ 0)",
    ),
    e(
        "shear_band",
        "band",
        "1",
        Shape::Cells,
        "band mask: 1 where a bulk cell's γ̇ exceeds 0.8 of its row's largest, else 0",
    ),
    e(
        "theta_x_profile",
        "θx(y)",
        "rad",
        Shape::AlongY,
        "θx(y): mean θx of the grains of each y column",
    ),
    e(
        "surface_height",
        "h(y)",
        "m",
        Shape::AlongY,
        "h(y): height z where φ falls to half the mean bulk φ",
    ),
    e(
        "band_centre",
        "band centre",
        "m",
        Shape::AlongZ,
        "band centre y per height z, from an erf fit of v_x(y)",
    ),
    e(
        "band_width",
        "band width",
        "m",
        Shape::AlongZ,
        "band width W per height z, from the same fit",
    ),
    e(
        "theta_x_mean",
        "θx mean",
        "rad",
        Shape::Scalar,
        "mean θx of all grains",
    ),
    e(
        "theta_x_band",
        "θx band",
        "rad",
        Shape::Scalar,
        "mean θx of the grains whose centre is in a band cell",
    ),
    e(
        "theta_x_outside_band",
        "θx outside",
        "rad",
        Shape::Scalar,
        "mean θx of the grains whose centre is in a bulk cell outside the band",
    ),
    e(
        "packing_fraction_band",
        "φ band",
        "1",
        Shape::Scalar,
        "mean φ over the band cells",
    ),
    e(
        "packing_fraction_outside_band",
        "φ outside",
        "1",
        Shape::Scalar,
        "mean φ over the bulk cells outside the band",
    ),
    e(
        "friction_coefficient_band",
        "μ band",
        "1",
        Shape::Scalar,
        "mean μ over the band cells",
    ),
    e(
        "shear_stress_band",
        "τ band",
        "Pa",
        Shape::Scalar,
        "mean τ over the band cells",
    ),
    e(
        "pressure_band",
        "P band",
        "Pa",
        Shape::Scalar,
        "mean P over the band cells",
    ),
    e(
        "surface_depression_band",
        "depression",
        "m",
        Shape::Scalar,
        "mean h of the columns topped outside the band minus h at the band",
    ),
];

/// Index of `name` in [`CATALOGUE`].
pub fn index_of(name: &str) -> Option<usize> {
    CATALOGUE.iter().position(|e| e.name == name)
}

#[cfg(feature = "wire")]
/// Where each quantity sits in a fields slice of a grid of `ny` × `nz` cells: the y edges
/// (ny + 1), the z edges (nz + 1), then for each catalogue entry in order its values followed by
/// their standard errors (a cell field has ny·nz values, index `iz * ny + iy`; a y profile ny; a
/// z profile nz; a scalar 1). Missing values are NaN.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldsLayout {
    /// Cells along y.
    pub ny: usize,
    /// Cells along z.
    pub nz: usize,
}

#[cfg(feature = "wire")]
impl FieldsLayout {
    /// The layout of the grid in `header`.
    pub fn of(header: &FieldsHeader) -> Self {
        Self {
            ny: header.ny as usize,
            nz: header.nz as usize,
        }
    }

    /// Values of one entry of `shape`.
    pub fn values_of(&self, shape: Shape) -> usize {
        match shape {
            Shape::Cells => self.ny * self.nz,
            Shape::AlongY => self.ny,
            Shape::AlongZ => self.nz,
            Shape::Scalar => 1,
        }
    }

    /// Range of the y edges.
    pub fn y_edges(&self) -> std::ops::Range<usize> {
        0..self.ny + 1
    }

    /// Range of the z edges.
    pub fn z_edges(&self) -> std::ops::Range<usize> {
        let s = self.ny + 1;
        s..s + self.nz + 1
    }

    /// Ranges of the values and of the standard errors of catalogue entry `index`.
    pub fn entry(&self, index: usize) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
        let mut start = self.ny + self.nz + 2;
        for (i, e) in CATALOGUE.iter().enumerate() {
            let n = self.values_of(e.shape);
            if i == index {
                return (start..start + n, start + n..start + 2 * n);
            }
            start += 2 * n;
        }
        (start..start, start..start)
    }

    /// Floats in the slice.
    pub fn len(&self) -> usize {
        self.ny
            + self.nz
            + 2
            + CATALOGUE
                .iter()
                .map(|e| 2 * self.values_of(e.shape))
                .sum::<usize>()
    }

    /// True for an empty grid.
    pub fn is_empty(&self) -> bool {
        self.ny == 0 || self.nz == 0
    }

    /// Check that `data` holds the whole layout.
    pub fn check(&self, data: &[f32]) -> Result<(), ProtocolError> {
        if data.len() < self.len() {
            return Err(ProtocolError::Truncated {
                needed: self.len(),
                present: data.len(),
            });
        }
        Ok(())
    }
}

#[cfg(feature = "wire")]
/// Values and standard errors of one entry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Values<'a> {
    /// The catalogue entry.
    pub entry: &'a Entry,
    /// Values (NaN where undefined).
    pub value: &'a [f32],
    /// Standard errors (NaN until two batches are complete).
    pub error: &'a [f32],
}

#[cfg(feature = "wire")]
/// A fields frame held by a client, live or replayed: the header and the slice.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldsFrame {
    /// Header.
    pub header: FieldsHeader,
    /// The slice, laid out by [`FieldsLayout`].
    pub data: Vec<f32>,
}

#[cfg(feature = "wire")]
impl FieldsFrame {
    /// A frame of a live header (exact protocol version), its slice checked against the layout.
    pub fn new(header: FieldsHeader, data: Vec<f32>) -> Result<Self, ProtocolError> {
        header.header.check()?;
        Self::with_layout_checked(header, data)
    }

    /// A frame read back from a recording (an earlier protocol version is fine, see
    /// [`crate::protocol::FrameHeader::check_recorded`]).
    pub fn recorded(header: FieldsHeader, data: Vec<f32>) -> Result<Self, ProtocolError> {
        header.header.check_recorded()?;
        Self::with_layout_checked(header, data)
    }

    fn with_layout_checked(header: FieldsHeader, data: Vec<f32>) -> Result<Self, ProtocolError> {
        FieldsLayout::of(&header).check(&data)?;
        Ok(Self { header, data })
    }

    /// The layout.
    pub fn layout(&self) -> FieldsLayout {
        FieldsLayout::of(&self.header)
    }

    /// Cell edges along y, m.
    pub fn y_edges(&self) -> &[f32] {
        &self.data[self.layout().y_edges()]
    }

    /// Cell edges along z, m.
    pub fn z_edges(&self) -> &[f32] {
        &self.data[self.layout().z_edges()]
    }

    /// Entry `name` of the catalogue.
    pub fn get(&self, name: &str) -> Option<Values<'_>> {
        let i = index_of(name)?;
        let (v, e) = self.layout().entry(i);
        Some(Values {
            entry: &CATALOGUE[i],
            value: &self.data[v],
            error: &self.data[e],
        })
    }
}

#[cfg(feature = "wire")]
#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::FrameHeader;

    #[test]
    fn names_are_unique_and_found() {
        for (i, e) in CATALOGUE.iter().enumerate() {
            assert_eq!(index_of(e.name), Some(i), "{}", e.name);
        }
        assert_eq!(index_of("nope"), None);
    }

    #[test]
    fn frame_reads_back_what_was_laid_out() {
        let header = FieldsHeader {
            header: FrameHeader::new(1, 10, 0.5),
            ny: 4,
            nz: 2,
            ..FieldsHeader::default()
        };
        let layout = FieldsLayout::of(&header);
        let mut data = vec![f32::NAN; layout.len()];
        let i = index_of("theta_x_band").unwrap_or(0);
        let (v, e) = layout.entry(i);
        data[v.start] = 0.3;
        data[e.start] = 0.01;
        let frame = FieldsFrame::new(header, data).unwrap_or_else(|e| panic!("{e}"));
        let got = frame.get("theta_x_band").unwrap_or_else(|| panic!("entry"));
        assert_eq!((got.value, got.error), (&[0.3f32][..], &[0.01f32][..]));
        assert_eq!(
            frame.get("packing_fraction").map(|v| v.value.len()),
            Some(8)
        );
        assert!(FieldsFrame::new(header, vec![0.0; 3]).is_err());
    }

    #[test]
    fn fields_layout_is_contiguous() {
        let layout = FieldsLayout { ny: 5, nz: 3 };
        assert_eq!(layout.y_edges(), 0..6);
        assert_eq!(layout.z_edges(), 6..10);
        let mut end = 10;
        for i in 0..CATALOGUE.len() {
            let (v, e) = layout.entry(i);
            assert_eq!(v.start, end);
            assert_eq!(v.end, e.start);
            assert_eq!(v.len(), e.len());
            end = e.end;
        }
        assert_eq!(end, layout.len());
        assert!(layout.check(&vec![0.0; layout.len() - 1]).is_err());
    }
}
