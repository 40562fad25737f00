//! `lsc export REC.mcap --vtk DIR` on a real recording of the demo cell, read back with the
//! VTK library itself (Python `vtk` from PyPI, the readers ParaView uses): point counts, a
//! radius, a θx and a body id against the recording's `/grains`, the field arrays and the grid
//! dimensions against its `/fields`, the `.pvd` times against the simulated times; and bad
//! input (not an MCAP file, a directory that cannot be made) refused with exit status 2, a
//! recording cut near its start named as damaged with exit status 4. And
//! `lscd run --vtk-every`: the same files written as a run goes, continued by a resumed run.

use lsc_shared::fields::{CATALOGUE, Shape};
use lsc_shared::protocol::{Command, ControlRequest};
use lsc_shared::record::{
    GrainsSnapshot, TOPIC_FIELDS, TOPIC_GRAINS, decode_fields, decode_grains,
};
use lsc_tests::{Daemon, binary, client, python_with, scratch, unique_name};
use serde_json::Value;
use std::path::Path;
use std::process::{Command as Process, Output};
use std::sync::OnceLock;

/// Run program `name` of the workspace with `args` to its end.
fn run(name: &str, args: &[&str]) -> Output {
    Process::new(binary(name))
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("start {name}: {e}"))
}

fn lsc(args: &[&str]) -> Output {
    run("lsc", args)
}

/// Reads what the export wrote with VTK's XML readers; prints JSON.
const READ_BACK: &str = r#"
import json, sys, xml.etree.ElementTree as ET
import vtk
from vtk.util.numpy_support import vtk_to_numpy
out_dir, grain = sys.argv[1], int(sys.argv[2])
out = {}
r = vtk.vtkXMLPolyDataReader()
r.SetFileName(out_dir + "/particles_000001.vtp")
r.Update()
p = r.GetOutput()
pd = p.GetPointData()
out["points"] = p.GetNumberOfPoints()
out["verts"] = p.GetNumberOfVerts()
out["point_arrays"] = sorted(pd.GetArrayName(i) for i in range(pd.GetNumberOfArrays()))
out["components"] = {pd.GetArrayName(i): pd.GetArray(i).GetNumberOfComponents()
                     for i in range(pd.GetNumberOfArrays())}
out["first_point"] = list(p.GetPoint(0))
out["radius0"] = float(vtk_to_numpy(pd.GetArray("radius"))[0])
out["theta_x"] = float(vtk_to_numpy(pd.GetArray("theta_x"))[grain])
out["body_id"] = int(vtk_to_numpy(pd.GetArray("body_id"))[grain])
out["axis"] = [float(v) for v in vtk_to_numpy(pd.GetArray("axis"))[grain]]
r = vtk.vtkXMLRectilinearGridReader()
r.SetFileName(out_dir + "/fields_000001.vtr")
r.Update()
g = r.GetOutput()
cd = g.GetCellData()
out["dimensions"] = list(g.GetDimensions())
out["cells"] = g.GetNumberOfCells()
out["cell_arrays"] = sorted(cd.GetArrayName(i) for i in range(cd.GetNumberOfArrays()))
out["packing_fraction"] = [float(v) for v in vtk_to_numpy(cd.GetArray("packing_fraction"))]
out["z_edges"] = [float(v) for v in vtk_to_numpy(g.GetZCoordinates())]
for name in ("particles", "fields"):
    root = ET.parse(out_dir + "/" + name + ".pvd").getroot()
    out[name + "_pvd"] = [[float(d.get("timestep")), d.get("file")] for d in root.iter("DataSet")]
print(json.dumps(out))
"#;

/// The `/grains` snapshots and the `/fields` frames of a recording, decoded with the shared
/// decoders.
fn recorded(path: &Path) -> (Vec<GrainsSnapshot>, Vec<lsc_shared::fields::FieldsFrame>) {
    let bytes = std::fs::read(path).expect("recording");
    let (mut grains, mut fields) = (Vec::new(), Vec::new());
    for m in mcap::MessageStream::new(&bytes).expect("mcap") {
        let m = m.expect("message");
        match m.channel.topic.as_str() {
            TOPIC_GRAINS => grains.push(decode_grains(&m.data).expect("grains")),
            TOPIC_FIELDS => fields.push(decode_fields(&m.data).expect("fields")),
            _ => {}
        }
    }
    (grains, fields)
}

#[test]
fn a_recording_exports_to_vtk_files_that_vtk_reads_back() {
    let dir = scratch("export");
    let name = unique_name("export");
    let rec = dir.join("run.mcap");
    let rec_s = rec.to_string_lossy().into_owned();
    let mut d = Daemon::recording_demo(&dir, &name, &rec);
    let started = std::time::Instant::now();
    // Status is served first; control may take a moment longer to open.
    let faster = ControlRequest::new(1, Command::SetRecordParticlesRate).with_value(10.0);
    let set = (0..100).find_map(|_| {
        let reply = client::request(&name, faster);
        if reply.is_none() {
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
        reply
    });
    assert!(set.is_some(), "rate set: {}", d.log_text());
    client::wait_for(&name, 60, |s| s.averaging_samples >= 2);
    // The first snapshot is recorded at the start, the next when the default period (5 s) is
    // over; from then on at 10 Hz, and `/grains` with the first and every 12th after it.
    let enough = std::time::Duration::from_millis(8000);
    std::thread::sleep(enough.saturating_sub(started.elapsed()));
    assert!(client::request(&name, ControlRequest::new(2, Command::Stop)).is_some());
    assert_eq!(d.wait(60), Some(0), "{}", d.log_text());

    let out = dir.join("vtk");
    let out_s = out.to_string_lossy().into_owned();
    let o = lsc(&["export", &rec_s, "--vtk", &out_s]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{}\n{stdout}",
        String::from_utf8_lossy(&o.stderr)
    );
    let (grains, fields) = recorded(&rec);
    assert!(grains.len() >= 2, "{} grain snapshots", grains.len());
    assert!(!fields.is_empty());
    assert!(
        stdout.contains(&format!("{} particle files", grains.len()))
            && stdout.contains(&format!("{} field files", fields.len())),
        "{stdout}"
    );

    // A grain of the first snapshot that is not the first, to check the per-grain arrays line
    // up with the points: its first subsphere's point index.
    let first = &grains[0];
    let k = 3.min(first.grains.len() - 1);
    let point: usize = first.grains[..k]
        .iter()
        .map(|g| g.sphere_count as usize)
        .sum();
    static VTK: OnceLock<Option<std::path::PathBuf>> = OnceLock::new();
    let o = python_with(&VTK, "vtk", "python-vtk", &["vtk"])
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .args(["-c", READ_BACK, &out_s, &point.to_string()])
        .output()
        .expect("python3");
    assert!(
        o.status.success(),
        "python vtk failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let vtk: Value = serde_json::from_slice(&o.stdout).expect("JSON");

    assert_eq!(
        vtk["points"],
        first.spheres.len(),
        "one point per subsphere"
    );
    assert_eq!(
        vtk["verts"],
        first.spheres.len(),
        "one vertex cell per point"
    );
    assert!(
        first.spheres.len() > first.grains.len(),
        "rods: several subspheres per grain"
    );
    assert_eq!(
        vtk["point_arrays"],
        serde_json::json!(["axis", "body_id", "radius", "theta_x", "velocity"])
    );
    assert_eq!(vtk["components"]["velocity"], 3);
    assert_eq!(vtk["components"]["axis"], 3);
    assert_eq!(vtk["radius0"], f64::from(first.spheres[0].radius));
    assert_eq!(
        vtk["first_point"][2],
        f64::from(first.spheres[0].position[2])
    );
    let grain = first.grains[k];
    assert_eq!(vtk["body_id"], grain.id);
    assert_eq!(vtk["theta_x"], f64::from(grain.theta_x_rad));
    assert!((0.0..=std::f32::consts::FRAC_PI_2).contains(&grain.theta_x_rad));
    assert_eq!(vtk["axis"][1], f64::from(grain.axis[1]));

    let frame = &fields[0];
    let (ny, nz) = (frame.header.ny as u64, frame.header.nz as u64);
    assert_eq!(vtk["dimensions"], serde_json::json!([2, ny + 1, nz + 1]));
    assert_eq!(vtk["cells"], ny * nz);
    let mut names: Vec<String> = CATALOGUE
        .iter()
        .filter(|e| e.shape == Shape::Cells)
        .flat_map(|e| [e.name.to_string(), format!("{}_error", e.name)])
        .collect();
    names.sort();
    assert_eq!(vtk["cell_arrays"], serde_json::json!(names));
    let phi = frame.get("packing_fraction").expect("φ");
    let exported: Vec<f64> = vtk["packing_fraction"]
        .as_array()
        .map(|a| a.iter().map(|v| v.as_f64().unwrap_or(f64::NAN)).collect())
        .unwrap_or_default();
    let expected: Vec<f64> = phi.value.iter().map(|v| f64::from(*v)).collect();
    assert_eq!(exported.len(), expected.len());
    for (a, b) in exported.iter().zip(&expected) {
        assert!(a == b || (a.is_nan() && b.is_nan()), "φ {a} vs {b}");
    }
    assert_eq!(
        vtk["z_edges"][1],
        f64::from(frame.z_edges()[1]),
        "exact edges"
    );

    let times = |key: &str| -> Vec<f64> {
        vtk[key]
            .as_array()
            .map(|a| {
                a.iter()
                    .map(|d| d[0].as_f64().unwrap_or(f64::NAN))
                    .collect()
            })
            .unwrap_or_default()
    };
    let grain_times: Vec<f64> = grains.iter().map(|g| g.header.sim_time_s).collect();
    let field_times: Vec<f64> = fields.iter().map(|f| f.header.header.sim_time_s).collect();
    assert_eq!(times("particles_pvd"), grain_times);
    assert_eq!(times("fields_pvd"), field_times);
    assert_eq!(vtk["fields_pvd"][0][1], "fields_000001.vtr");
}

/// Every file of both collections in a directory, read with VTK's readers: per collection the
/// (time, points or cells, and for fields the cells where φ is finite) of each entry; prints
/// JSON.
const READ_SERIES: &str = r#"
import json, os, sys, xml.etree.ElementTree as ET
import vtk
from vtk.util.numpy_support import vtk_to_numpy
out_dir = sys.argv[1]
out = {}
for name, reader in (("particles", vtk.vtkXMLPolyDataReader), ("fields", vtk.vtkXMLRectilinearGridReader)):
    path = os.path.join(out_dir, name + ".pvd")
    out[name] = []
    if not os.path.exists(path):
        continue
    for d in ET.parse(path).getroot().iter("DataSet"):
        r = reader()
        r.SetFileName(os.path.join(out_dir, d.get("file")))
        r.Update()
        o = r.GetOutput()
        if name == "particles":
            size = o.GetNumberOfPoints()
        else:
            phi = vtk_to_numpy(o.GetCellData().GetArray("packing_fraction"))
            size = int((phi == phi).sum())
        out[name].append([float(d.get("timestep")), d.get("file"), size])
print(json.dumps(out))
"#;

/// The collections of `dir` read back with Python `vtk`.
fn read_series(dir: &Path) -> Value {
    static VTK: OnceLock<Option<std::path::PathBuf>> = OnceLock::new();
    let o = python_with(&VTK, "vtk", "python-vtk", &["vtk"])
        .env("PYTHONDONTWRITEBYTECODE", "1")
        .args(["-c", READ_SERIES, &dir.to_string_lossy()])
        .output()
        .expect("python3");
    assert!(
        o.status.success(),
        "python vtk failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).expect("JSON")
}

fn lscd(args: &[&str]) -> Output {
    run("lscd", args)
}

/// `lscd run --vtk-every`: the demo run headless to 0.02 s with files every 0.005 s and the
/// averages from the start, then resumed from its checkpoint at the end to 0.03 s into the same
/// directory. Every particle file holds every subsphere (600 rods of 5), the times are the
/// multiples of the interval (to a step), the field files come once the averages have samples,
/// and the resumed run continues the collections without a repeated or backward time.
#[test]
fn a_run_writes_vtk_files_as_it_goes_and_a_resumed_run_continues_the_series() {
    let dir = scratch("vtk-every");
    let out = dir.join("vtk");
    let out_s = out.to_string_lossy().into_owned();
    let checkpoint = dir.join("run.checkpoint.json");
    let checkpoint_s = checkpoint.to_string_lossy().into_owned();
    let name = unique_name("vtk-every");
    let o = lscd(&[
        "run",
        "--preset",
        "demo",
        "--headless",
        "--name",
        &name,
        "--until",
        "0.02",
        "--average-from",
        "0",
        "--checkpoint",
        &checkpoint_s,
        "--vtk-every",
        "0.005",
        &out_s,
    ]);
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{log}");
    assert!(log.contains("VTK files: "), "{log}");
    let first = read_series(&out);
    let entries = |v: &Value, key: &str| -> Vec<(f64, String, u64)> {
        v[key]
            .as_array()
            .map(|a| {
                a.iter()
                    .map(|e| {
                        let t = e[0].as_f64().unwrap_or(f64::NAN);
                        let file = e[1].as_str().unwrap_or_default().to_string();
                        (t, file, e[2].as_u64().unwrap_or(0))
                    })
                    .collect()
            })
            .unwrap_or_default()
    };
    let particles = entries(&first, "particles");
    let times: Vec<f64> = particles.iter().map(|p| p.0).collect();
    assert!((4..=5).contains(&particles.len()), "{first}");
    assert_eq!(times[0], 0.0, "{first}");
    for (k, t) in times.iter().enumerate() {
        let due = 0.005 * k as f64;
        assert!(
            *t >= due - 1e-12 && *t < due + 1e-4,
            "file {k} at {t} s: {first}"
        );
    }
    assert!(
        particles.iter().all(|p| p.2 == 3000),
        "every subsphere: {first}"
    );
    assert_eq!(particles[0].1, "particles_000001.vtp");
    let fields = entries(&first, "fields");
    assert_eq!(
        fields.len(),
        particles.len() - 1,
        "not before a sample: {first}"
    );
    assert!(fields.iter().all(|f| f.2 > 0), "φ in some cells: {first}");

    let o = lscd(&[
        "run",
        "--resume",
        &checkpoint_s,
        "--headless",
        "--until",
        "0.03",
        "--vtk-every",
        "0.005",
        &out_s,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let resumed = read_series(&out);
    let after = entries(&resumed, "particles");
    assert_eq!(
        after[..particles.len()],
        particles[..],
        "the files before the checkpoint kept: {resumed}"
    );
    let times: Vec<f64> = after.iter().map(|p| p.0).collect();
    assert!(times.windows(2).all(|w| w[1] > w[0]), "{resumed}");
    assert!(*times.last().unwrap_or(&0.0) >= 0.025, "{resumed}");
    assert!(after.iter().all(|p| p.2 == 3000), "{resumed}");
    assert!(
        entries(&resumed, "fields").len() > fields.len(),
        "{resumed}"
    );
}

#[test]
fn bad_vtk_output_is_refused_with_status_2_naming_the_option() {
    let dir = scratch("vtk-every-bad");
    let a_file = dir.join("a-file");
    std::fs::write(&a_file, "").expect("write");
    let under_a_file = a_file.join("vtk").to_string_lossy().into_owned();
    for (args, expected) in [
        (
            vec!["0", "out"],
            "--vtk-every SECONDS = 0: allowed a finite number of seconds > 0".to_string(),
        ),
        (
            vec!["never", "out"],
            "--vtk-every SECONDS = never: allowed".to_string(),
        ),
        (
            vec!["0.01", &under_a_file],
            format!("--vtk-every DIR = {under_a_file}: cannot write in the directory"),
        ),
    ] {
        let mut all = vec![
            "run",
            "--preset",
            "demo",
            "--headless",
            "--until",
            "0.001",
            "--vtk-every",
        ];
        all.extend(args);
        let o = lscd(&all);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{all:?}: {err}");
        assert!(err.contains(&expected), "{all:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn bad_input_is_refused_with_status_2_naming_the_path() {
    let dir = scratch("export-bad");
    let not_mcap = dir.join("notes.txt");
    std::fs::write(&not_mcap, "not a recording\n").expect("write");
    let not_mcap_s = not_mcap.to_string_lossy().into_owned();
    let out_s = dir.join("out").to_string_lossy().into_owned();
    let o = lsc(&["export", &not_mcap_s, "--vtk", &out_s]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("REC = {not_mcap_s}: not an MCAP file")),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");

    let missing_s = dir.join("missing.mcap").to_string_lossy().into_owned();
    let o = lsc(&["export", &missing_s, "--vtk", &out_s]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("REC = {missing_s}: cannot read it")),
        "{err}"
    );

    // Damage near the start is named, not hidden behind "nothing to export": exit 4.
    let demo = std::fs::read("../recordings/demo.mcap").expect("the sample recording");
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &demo[..3000]).expect("write");
    let cut_s = cut.to_string_lossy().into_owned();
    let o = lsc(&["export", &cut_s, "--vtk", &out_s]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(4), "{err}");
    assert!(
        err.contains("damaged: ") && err.contains("\n  byte ") && err.contains(": chunk: claims"),
        "{err}"
    );
    assert!(!err.contains("is it a recording"), "{err}");

    // A recording (just its magic and header) and a directory under a regular file.
    let rec = lsc_tests::write_file(&dir, "empty.mcap", "");
    std::fs::write(&rec, b"\x89MCAP0\r\n").expect("write");
    let under_a_file = format!("{not_mcap_s}/vtk");
    let o = lsc(&["export", &rec, "--vtk", &under_a_file]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!(
            "--vtk = {under_a_file}: cannot create the directory"
        )),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}
