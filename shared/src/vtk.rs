//! VTK XML files of grains and fields for ParaView (or VisIt, or anything that reads VTK),
//! written with `vtkio` (feature `vtk`): what `lsc export --vtk` writes from a recording and
//! `lscd run --vtk-every` writes during a run, so both give the same files.
//!
//! - a grains snapshot → `particles_NNNNNN.vtp` (PolyData): one point (and one vertex cell) per
//!   subsphere at its centre, with point data `radius` (m), `body_id` (the grain's index in the
//!   run), `velocity` (m/s, the subsphere's: v + ω × arm), `theta_x` (rad, the grain's angle to
//!   the flow direction x in [0, π/2]; NaN for plain spheres) and `axis` (the grain's long axis,
//!   a unit vector; NaN for plain spheres), the last two the same for every subsphere of a
//!   grain. In ParaView: Glyph with Sphere, Scale Array `radius`, scale factor 2 (the glyph's
//!   radius is 0.5), or Point Gaussian with Scale Array `radius`.
//! - a fields frame → `fields_NNNNNN.vtr` (RectilinearGrid): the cell's y–z grid at its exact
//!   edges (m), one cell thick along x (0 to the cell's length), with every cell field of the
//!   catalogue and its standard error (`NAME_error`) as cell data (NaN where the scene has no
//!   such value).
//! - `particles.pvd` and `fields.pvd`: the collections, each file at its simulated time (s), in
//!   written order, so ParaView's time slider runs through the run.
//!
//! Data arrays are written inline, binary (base64), little-endian; that is what `vtkio` 0.6
//! writes. It cannot write `.pvd` collections, which are a few lines of XML written here.

use crate::fields::{CATALOGUE, FieldsFrame, FieldsLayout, Shape};
use crate::record::GrainsSnapshot;
use std::io::Write;
use std::path::{Path, PathBuf};
use vtkio::model::{
    Attribute, Attributes, ByteOrder, Coordinates, DataArray, DataSet, ElementType, Extent,
    IOBuffer, PolyDataPiece, RectilinearGridPiece, Version, VertexNumbers, Vtk,
};

/// Name of the particles collection in an output directory.
pub const PARTICLES_COLLECTION: &str = "particles.pvd";
/// Name of the fields collection in an output directory.
pub const FIELDS_COLLECTION: &str = "fields.pvd";

/// A series of VTK files in one directory with its two collections: each write adds a file
/// and its simulated time.
#[derive(Debug, Clone, Default)]
pub struct VtkSeries {
    dir: PathBuf,
    /// Particle files written (or kept from before): simulated time, s, and file name.
    particles: Vec<(f64, String)>,
    /// Field files: simulated time, s, and file name.
    fields: Vec<(f64, String)>,
}

impl VtkSeries {
    /// A new series in `dir`, created if missing.
    pub fn create(dir: &Path) -> std::io::Result<Self> {
        std::fs::create_dir_all(dir)?;
        Ok(Self {
            dir: dir.to_path_buf(),
            ..Self::default()
        })
    }

    /// Continue the series in `dir` from simulated time `from_s`: the files its collections
    /// list before that time are kept (a resumed run goes on where its checkpoint was), those
    /// at or after it are left out of the collections and superseded as the run writes again.
    /// A directory without collections starts a new series. Checks that `dir` is writable.
    pub fn resume(dir: &Path, from_s: f64) -> std::io::Result<Self> {
        let mut series = Self::create(dir)?;
        for (name, files) in [
            (PARTICLES_COLLECTION, &mut series.particles),
            (FIELDS_COLLECTION, &mut series.fields),
        ] {
            if let Ok(text) = std::fs::read_to_string(dir.join(name)) {
                *files = read_collection(&text);
            }
        }
        series.truncate_from(from_s);
        let probe = dir.join(".lsc-write-test");
        std::fs::write(&probe, b"").and_then(|()| std::fs::remove_file(&probe))?;
        Ok(series)
    }

    /// Leave the files at or after simulated time `from_s` out of the collections (a run that
    /// goes back in time, by a resume or a rewind, writes them again; their numbers are reused).
    pub fn truncate_from(&mut self, from_s: f64) {
        self.particles.retain(|(t, _)| *t < from_s);
        self.fields.retain(|(t, _)| *t < from_s);
    }

    /// The directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Particle files in the collection.
    pub fn particle_files(&self) -> usize {
        self.particles.len()
    }

    /// Field files in the collection.
    pub fn field_files(&self) -> usize {
        self.fields.len()
    }

    /// Write `grains` as the next particle file. The error names the file.
    pub fn write_grains(&mut self, grains: &GrainsSnapshot) -> Result<(), String> {
        let name = next_name("particles", "vtp", &self.particles);
        write_particles(grains, &self.dir.join(&name)).map_err(|e| self.cannot_write(&name, e))?;
        self.particles.push((grains.header.sim_time_s, name));
        Ok(())
    }

    /// Write `frame` as the next field file. The error names the file.
    pub fn write_fields(&mut self, frame: &FieldsFrame) -> Result<(), String> {
        let name = next_name("fields", "vtr", &self.fields);
        write_fields(frame, &self.dir.join(&name)).map_err(|e| self.cannot_write(&name, e))?;
        self.fields.push((frame.header.header.sim_time_s, name));
        Ok(())
    }

    /// Write both collections (each one that lists a file), replacing them atomically (a
    /// temporary file renamed), so that a run stopped at any moment leaves valid ones.
    pub fn write_collections(&self) -> Result<(), String> {
        for (name, files) in [
            (PARTICLES_COLLECTION, &self.particles),
            (FIELDS_COLLECTION, &self.fields),
        ] {
            if files.is_empty() {
                continue;
            }
            let path = self.dir.join(name);
            let partial = self.dir.join(format!(".{name}.partial"));
            write_collection(&partial, files)
                .and_then(|()| std::fs::rename(&partial, &path))
                .map_err(|e| format!("{}: cannot write it: {e}", path.display()))?;
        }
        Ok(())
    }

    fn cannot_write(&self, name: &str, e: vtkio::Error) -> String {
        format!("{}: cannot write it: {e}", self.dir.join(name).display())
    }
}

/// `STEM_NNNNNN.EXT` numbered one after the highest number among `files` (1 for none).
fn next_name(stem: &str, ext: &str, files: &[(f64, String)]) -> String {
    let highest = files
        .iter()
        .filter_map(|(_, f)| {
            f.strip_prefix(stem)?
                .strip_prefix('_')?
                .strip_suffix(ext)?
                .strip_suffix('.')?
                .parse::<u64>()
                .ok()
        })
        .max()
        .unwrap_or(0);
    format!("{stem}_{:06}.{ext}", highest + 1)
}

/// The (time, file) entries of a collection written by [`write_collection`] (other lines
/// ignored).
fn read_collection(text: &str) -> Vec<(f64, String)> {
    let attribute = |line: &str, key: &str| -> Option<String> {
        let from = line.find(&format!("{key}=\""))? + key.len() + 2;
        let len = line[from..].find('"')?;
        Some(line[from..from + len].to_string())
    };
    text.lines()
        .filter(|l| l.trim_start().starts_with("<DataSet"))
        .filter_map(|l| {
            let t = attribute(l, "timestep")?.parse::<f64>().ok()?;
            Some((t, attribute(l, "file")?))
        })
        .collect()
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::FrameHeader;
    use crate::record::{RecordedGrain, RecordedSphere};

    fn snapshot(time_s: f64) -> GrainsSnapshot {
        let sphere = |x: f32| RecordedSphere {
            position: [x, 0.01, 0.02],
            radius: 0.0015,
            velocity: [0.1, 0.0, 0.0],
        };
        GrainsSnapshot {
            header: FrameHeader::new(1, 10, time_s),
            total: 2,
            stride: 1,
            grains: vec![
                RecordedGrain {
                    id: 0,
                    axis: [1.0, 0.0, 0.0],
                    theta_x_rad: 0.0,
                    sphere_count: 2,
                },
                RecordedGrain {
                    id: 1,
                    axis: [f32::NAN; 3],
                    theta_x_rad: f32::NAN,
                    sphere_count: 1,
                },
            ],
            spheres: vec![sphere(0.0), sphere(0.001), sphere(0.01)],
        }
    }

    fn points_in(path: &Path) -> usize {
        let vtk = Vtk::import(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        match vtk.data {
            DataSet::PolyData { pieces, .. } => pieces
                .into_iter()
                .map(|p| match p {
                    vtkio::model::Piece::Inline(p) => p.points.len() / 3,
                    _ => 0,
                })
                .sum(),
            other => panic!("not PolyData: {other:?}"),
        }
    }

    /// A series written, resumed from the middle and written again: the collection lists the
    /// files before the resume time and the new ones (whose numbers follow the kept ones), each
    /// file reads back with its subspheres.
    #[test]
    fn a_resumed_series_keeps_what_came_before_and_supersedes_the_rest() {
        let dir = std::env::temp_dir().join(format!("lsc-vtk-series-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut series = VtkSeries::create(&dir).unwrap_or_else(|e| panic!("{e}"));
        for t in [0.1, 0.2, 0.3] {
            series
                .write_grains(&snapshot(t))
                .unwrap_or_else(|e| panic!("{e}"));
        }
        series.write_collections().unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(points_in(&dir.join("particles_000003.vtp")), 3);

        let mut resumed = VtkSeries::resume(&dir, 0.25).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(resumed.particle_files(), 2, "0.1 and 0.2 kept");
        assert_eq!(resumed.field_files(), 0);
        resumed
            .write_grains(&snapshot(0.25))
            .unwrap_or_else(|e| panic!("{e}"));
        resumed
            .write_collections()
            .unwrap_or_else(|e| panic!("{e}"));
        let text = std::fs::read_to_string(dir.join(PARTICLES_COLLECTION))
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            read_collection(&text),
            vec![
                (0.1, "particles_000001.vtp".to_string()),
                (0.2, "particles_000002.vtp".to_string()),
                (0.25, "particles_000003.vtp".to_string()),
            ]
        );
        assert!(!dir.join(FIELDS_COLLECTION).exists(), "no fields written");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn numbering_follows_the_highest_kept_file() {
        let files = [
            (0.1, "particles_000002.vtp".to_string()),
            (0.2, "particles_000007.vtp".to_string()),
            (0.3, "other.vtp".to_string()),
        ];
        assert_eq!(
            next_name("particles", "vtp", &files),
            "particles_000008.vtp"
        );
        assert_eq!(next_name("fields", "vtr", &[]), "fields_000001.vtr");
    }
}
