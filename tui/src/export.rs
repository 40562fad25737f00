//! `lsc export REC.mcap --vtk DIR`: a recording as VTK XML files for ParaView (or VisIt, or
//! anything that reads VTK), written with `vtkio`.
//!
//! - every `/grains` message → `particles_NNNNNN.vtp` (PolyData): one point (and one vertex
//!   cell) per subsphere at its centre, with point data `radius` (m), `body_id` (the grain's
//!   index in the run), `velocity` (m/s, the subsphere's: v + ω × arm), `theta_x` (rad, the
//!   grain's angle to the flow direction x in [0, π/2]; NaN for plain spheres) and `axis` (the
//!   grain's long axis, a unit vector; NaN for plain spheres), the last two the same for every
//!   subsphere of a grain. In ParaView: Glyph with Sphere, Scale Array `radius`, scale factor 2
//!   (the glyph's radius is 0.5), or Point Gaussian with Scale Array `radius`.
//! - every `/fields` message → `fields_NNNNNN.vtr` (RectilinearGrid): the cell's y–z grid at
//!   its exact edges (m), one cell thick along x (0 to the cell's length), with every cell field
//!   of the catalogue and its standard error (`NAME_error`) as cell data (NaN where the scene
//!   has no such value).
//! - `particles.pvd` and `fields.pvd`: the collections, each file at its simulated time (s), in
//!   recorded order, so ParaView's time slider runs through the run.
//!
//! Data arrays are written inline, binary (base64), little-endian; that is what `vtkio` 0.6
//! writes. It cannot write `.pvd` collections, which are three lines of XML written here.

use lsc_shared::fields::{CATALOGUE, FieldsFrame, FieldsLayout, Shape};
use lsc_shared::record::{
    GrainsSnapshot, TOPIC_FIELDS, TOPIC_GRAINS, decode_fields, decode_grains,
};
use std::io::Write;
use std::path::Path;
use vtkio::model::{
    Attribute, Attributes, ByteOrder, Coordinates, DataArray, DataSet, ElementType, Extent,
    IOBuffer, PolyDataPiece, RectilinearGridPiece, Version, VertexNumbers, Vtk,
};

/// The first bytes of every MCAP file.
const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// Name of the particles collection in the output directory.
pub const PARTICLES_COLLECTION: &str = "particles.pvd";
/// Name of the fields collection in the output directory.
pub const FIELDS_COLLECTION: &str = "fields.pvd";

/// What an export wrote.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ExportSummary {
    /// Particle files (`.vtp`) written.
    pub particles: usize,
    /// Field files (`.vtr`) written.
    pub fields: usize,
    /// What the user should know: a damaged end, messages that could not be decoded, a
    /// recording without `/grains`.
    pub notes: Vec<String>,
}

/// Export the recording at `recording` into directory `dir` (created if missing). Errors name
/// the path and what is wrong with it: not readable, not an MCAP file, nothing to export, the
/// directory not creatable or a file in it not writable.
pub fn export_vtk(recording: &Path, dir: &Path) -> Result<ExportSummary, String> {
    let shown = recording.display();
    let bytes =
        std::fs::read(recording).map_err(|e| format!("REC = {shown}: cannot read it: {e}"))?;
    if !bytes.starts_with(MCAP_MAGIC) {
        return Err(format!(
            "REC = {shown}: not an MCAP file (it does not start with the MCAP magic bytes); give a recording of `lscd run --record FILE.mcap`"
        ));
    }
    std::fs::create_dir_all(dir).map_err(|e| {
        format!(
            "--vtk = {}: cannot create the directory: {e}",
            dir.display()
        )
    })?;
    let stream = mcap::MessageStream::new(&bytes)
        .map_err(|e| format!("REC = {shown}: not an MCAP recording: {e}"))?;
    let mut summary = ExportSummary::default();
    let mut particles = Vec::new();
    let mut fields = Vec::new();
    let mut undecodable = 0usize;
    let mut first_error = None;
    let mut saw_grains = false;
    for m in stream {
        let m = match m {
            Ok(m) => m,
            Err(e) => {
                summary.notes.push(format!(
                    "{shown}: read up to a damaged or missing end ({e}); the rest is lost"
                ));
                break;
            }
        };
        let topic = m.channel.topic.as_str();
        let cannot_write = |name: &str, e: vtkio::Error| {
            format!("--vtk = {}: cannot write {name}: {e}", dir.display())
        };
        let decoded = match topic {
            TOPIC_GRAINS => {
                saw_grains = true;
                decode_grains(&m.data).map(|grains| {
                    let name = format!("particles_{:06}.vtp", particles.len() + 1);
                    let written = write_particles(&grains, &dir.join(&name));
                    particles.push((grains.header.sim_time_s, name.clone()));
                    written.map_err(|e| cannot_write(&name, e))
                })
            }
            TOPIC_FIELDS => decode_fields(&m.data).map(|frame| {
                let name = format!("fields_{:06}.vtr", fields.len() + 1);
                let written = write_fields(&frame, &dir.join(&name));
                fields.push((frame.header.header.sim_time_s, name.clone()));
                written.map_err(|e| cannot_write(&name, e))
            }),
            _ => continue,
        };
        match decoded {
            Ok(written) => written?,
            Err(e) => {
                undecodable += 1;
                first_error.get_or_insert_with(|| format!("{topic}: {e}"));
            }
        }
    }
    if let Some(e) = first_error {
        summary.notes.push(format!(
            "{shown}: {undecodable} messages could not be decoded and were left out (first: {e})"
        ));
    }
    if !saw_grains {
        summary.notes.push(format!(
            "{shown}: no {TOPIC_GRAINS} channel (recorded by an lscd before it, or with no particle snapshots): no particle files"
        ));
    }
    if particles.is_empty() && fields.is_empty() {
        return Err(format!(
            "REC = {shown}: no {TOPIC_GRAINS} or {TOPIC_FIELDS} messages to export (is it a recording of `lscd run --record`?)"
        ));
    }
    for (collection, files) in [
        (PARTICLES_COLLECTION, &particles),
        (FIELDS_COLLECTION, &fields),
    ] {
        if !files.is_empty() {
            write_collection(&dir.join(collection), files).map_err(|e| {
                format!("--vtk = {}: cannot write {collection}: {e}", dir.display())
            })?;
        }
    }
    summary.particles = particles.len();
    summary.fields = fields.len();
    Ok(summary)
}

/// A point-data array of `num_comp` components per point.
fn point_array(name: &str, elem: ElementType, data: IOBuffer) -> Attribute {
    Attribute::DataArray(DataArray {
        name: name.to_string(),
        elem,
        data,
    })
}

fn scalars() -> ElementType {
    ElementType::Scalars {
        num_comp: 1,
        lookup_table: None,
    }
}

fn vtk_of(data: DataSet) -> Vtk {
    Vtk {
        version: Version::new((1, 0)),
        title: String::new(),
        byte_order: ByteOrder::LittleEndian,
        data,
        file_path: None,
    }
}

/// The grains of one snapshot as PolyData: a point and a vertex cell per subsphere.
fn write_particles(grains: &GrainsSnapshot, path: &Path) -> Result<(), vtkio::Error> {
    let n = grains.spheres.len();
    let mut points = Vec::with_capacity(3 * n);
    let mut radius = Vec::with_capacity(n);
    let mut velocity = Vec::with_capacity(3 * n);
    let mut body_id = Vec::with_capacity(n);
    let mut theta_x = Vec::with_capacity(n);
    let mut axis = Vec::with_capacity(3 * n);
    for (grain, spheres) in grains.grains_with_spheres() {
        for s in spheres {
            points.extend_from_slice(&s.position);
            radius.push(s.radius);
            velocity.extend_from_slice(&s.velocity);
            body_id.push(grain.id);
            theta_x.push(grain.theta_x_rad);
            axis.extend_from_slice(&grain.axis);
        }
    }
    let count = radius.len() as u64;
    let piece = PolyDataPiece {
        points: IOBuffer::F32(points),
        verts: Some(VertexNumbers::XML {
            connectivity: (0..count).collect(),
            offsets: (1..=count).collect(),
        }),
        lines: None,
        polys: None,
        strips: None,
        data: Attributes {
            point: vec![
                point_array("radius", scalars(), IOBuffer::F32(radius)),
                point_array("body_id", scalars(), IOBuffer::U64(body_id)),
                point_array("velocity", ElementType::Vectors, IOBuffer::F32(velocity)),
                point_array("theta_x", scalars(), IOBuffer::F32(theta_x)),
                point_array("axis", ElementType::Generic(3), IOBuffer::F32(axis)),
            ],
            cell: Vec::new(),
        },
    };
    vtk_of(DataSet::inline(piece)).export(path)
}

/// The cell fields of one frame as a RectilinearGrid one cell thick along x.
fn write_fields(frame: &FieldsFrame, path: &Path) -> Result<(), vtkio::Error> {
    let layout = FieldsLayout::of(&frame.header);
    let x_length = frame.header.x_length_m;
    let x: Vec<f32> = if x_length.is_finite() && x_length > 0.0 {
        vec![0.0, x_length as f32]
    } else {
        vec![0.0]
    };
    let mut cell = Vec::new();
    for (i, entry) in CATALOGUE.iter().enumerate() {
        if entry.shape != Shape::Cells {
            continue;
        }
        let (values, errors) = layout.entry(i);
        for (name, range) in [
            (entry.name.to_string(), values),
            (format!("{}_error", entry.name), errors),
        ] {
            cell.push(point_array(
                &name,
                scalars(),
                IOBuffer::F32(frame.data[range].to_vec()),
            ));
        }
    }
    let last = |n: usize| n.saturating_sub(1) as i32;
    let extent = Extent::Ranges([
        0..=last(x.len()),
        0..=last(frame.y_edges().len()),
        0..=last(frame.z_edges().len()),
    ]);
    let piece = RectilinearGridPiece {
        extent: extent.clone(),
        coords: Coordinates {
            x: IOBuffer::F32(x),
            y: IOBuffer::F32(frame.y_edges().to_vec()),
            z: IOBuffer::F32(frame.z_edges().to_vec()),
        },
        data: Attributes {
            point: Vec::new(),
            cell,
        },
    };
    vtk_of(DataSet::RectilinearGrid {
        extent,
        meta: None,
        pieces: vec![vtkio::model::Piece::Inline(Box::new(piece))],
    })
    .export(path)
}

/// A ParaView collection (`.pvd`): each file at its simulated time, s.
fn write_collection(path: &Path, files: &[(f64, String)]) -> std::io::Result<()> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(out, r#"<?xml version="1.0"?>"#)?;
    writeln!(
        out,
        r#"<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">"#
    )?;
    writeln!(out, "  <Collection>")?;
    for (time, file) in files {
        // Times not finite (a frame of an undefined time) are shown as 0 rather than break the
        // file.
        let t = if time.is_finite() { *time } else { 0.0 };
        writeln!(
            out,
            r#"    <DataSet timestep="{t}" group="" part="0" file="{file}"/>"#
        )?;
    }
    writeln!(out, "  </Collection>")?;
    writeln!(out, "</VTKFile>")?;
    out.flush()
}
