//! LAMMPS dumps coarse-grained by our engine: the atoms (`dump custom`: positions, velocities,
//! spins) and the touching pairs (`dump local` of `compute pair/local` and `property/local`:
//! the force on the first atom, normal and tangential, and the branch vector) of an exported
//! scene ([`super::export`]), read back into the engine's sphere state and contact list and
//! averaged by the same [`lsc_engine::analysis::RunningAverage`] as `lscd run --fields-out`, so
//! one analysis serves both codes.
//!
//! LAMMPS's `pair/local fx fy fz` of `pair_style granular` is the normal force on atom I from
//! atom J, `p1 p2 p3` the tangential force on I, `p10 p11 p12` the branch vector x_I − x_J
//! (minimum image); with `cutoff radius` both computes list only touching pairs, in the same
//! order. The atoms of `fix rigid/small` bodies are posed into their bodies by
//! [`super::rigid::pose_bodies`].

use super::lammps::{DumpFrame, parse_dump};
use super::rigid::pose_bodies;
use lsc_engine::analysis::all_fields_average;
use lsc_engine::analysis::average::{FieldAverages, RunInfo};
use lsc_engine::physics::{ContactView, SphereState};
use lsc_engine::scene::{BuildOptions, build};
use lsc_shared::scene::Scene;

/// File name of the atoms dump in an export directory.
pub const ATOMS_DUMP: &str = "atoms.dump";
/// File name of the contacts dump in an export directory.
pub const CONTACTS_DUMP: &str = "contacts.dump";

/// Columns of the atoms dump, in order.
pub const ATOM_COLUMNS: [&str; 13] = [
    "id", "type", "x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz", "radius", "mass",
];

/// Columns of the contacts dump, in order: the two atoms, the normal force on the first, the
/// tangential force on the first, the branch vector.
pub const CONTACT_COLUMNS: [&str; 11] = [
    "c_pair_atoms[1]",
    "c_pair_atoms[2]",
    "c_pair_forces[1]",
    "c_pair_forces[2]",
    "c_pair_forces[3]",
    "c_pair_forces[4]",
    "c_pair_forces[5]",
    "c_pair_forces[6]",
    "c_pair_forces[7]",
    "c_pair_forces[8]",
    "c_pair_forces[9]",
];

/// The LAMMPS commands that write both dumps every `${dump_every}` steps (the input script
/// defines the variable).
pub fn dump_commands() -> String {
    format!(
        "compute pair_forces all pair/local fx fy fz p1 p2 p3 p10 p11 p12 cutoff radius\n\
         compute pair_atoms all property/local patom1 patom2 cutoff radius\n\
         dump atoms all custom ${{dump_every}} {ATOMS_DUMP} {}\n\
         dump_modify atoms sort id format float %.17g\n\
         dump contacts all local ${{dump_every}} {CONTACTS_DUMP} {}\n\
         dump_modify contacts format float %.17g",
        ATOM_COLUMNS.join(" "),
        CONTACT_COLUMNS.join(" ")
    )
}

/// Simulated seconds between the dumped frames of an exported scene (100 samples per second,
/// as a `lscd run` samples its averages a few times per contact time's hundreds).
pub const DUMP_INTERVAL: f64 = 0.01;

/// File name of the dump clock ([`DumpClock`]) in an export directory.
pub const CLOCK_FILE: &str = "clock.json";

/// What the dumps were written with: the simulated time of LAMMPS's step 0 and its time step.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DumpClock {
    /// Simulated time at LAMMPS's step 0 (the scene's time at export), s.
    pub start_time: f64,
    /// LAMMPS's time step, s.
    pub dt: f64,
}

/// The sphere state of `template` (the built scene) with the positions, velocities and spins
/// of one atoms frame; the frame must hold every sphere once, by id = index + 1, grains as
/// type 1 and the cell's walls (kinematic) as types 2 and 3.
fn state_of(template: &SphereState, frame: &DumpFrame) -> Result<SphereState, String> {
    let n = template.position.len();
    if frame.rows.len() != n {
        return Err(format!(
            "atoms frame at step {}: {} atoms, the scene has {n} spheres",
            frame.step,
            frame.rows.len()
        ));
    }
    let mut state = template.clone();
    for row in &frame.rows {
        let id = row[0] as usize;
        if id == 0 || id > n || row[0].fract() != 0.0 {
            return Err(format!("atoms frame at step {}: id {}", frame.step, row[0]));
        }
        let i = id - 1;
        let wall = row[1] != 1.0;
        if wall != state.kinematic[i] {
            return Err(format!(
                "atom {id} is of type {} but sphere {i} is {}",
                row[1],
                if state.kinematic[i] {
                    "a wall sphere"
                } else {
                    "a grain"
                }
            ));
        }
        if (row[11] / state.radius[i] - 1.0).abs() > 1e-9 {
            return Err(format!(
                "atom {id}: radius {} m, sphere {i} has {} m",
                row[11], state.radius[i]
            ));
        }
        state.position[i] = [row[2], row[3], row[4]];
        state.velocity[i] = [row[5], row[6], row[7]];
        state.omega[i] = [row[8], row[9], row[10]];
    }
    Ok(state)
}

/// The touching contacts of one contacts frame as the analysis sees them: force on the first
/// atom (normal + tangential), branch vector, contact point midway through the overlap.
fn contacts_of(state: &SphereState, frame: &DumpFrame) -> Result<Vec<ContactView>, String> {
    let n = state.position.len();
    let mut out = Vec::with_capacity(frame.rows.len());
    for row in &frame.rows {
        let (a, b) = (row[0] as usize, row[1] as usize);
        if a == 0 || b == 0 || a > n || b > n {
            return Err(format!(
                "contacts frame at step {}: atoms {} and {}",
                frame.step, row[0], row[1]
            ));
        }
        let (i, j) = (a - 1, b - 1);
        let force = [row[2] + row[5], row[3] + row[6], row[4] + row[7]];
        let branch = [row[8], row[9], row[10]];
        let distance = branch.iter().map(|c| c * c).sum::<f64>().sqrt();
        let (ri, rj) = (state.radius[i], state.radius[j]);
        let overlap = ri + rj - distance;
        if distance == 0.0 || overlap.is_nan() || overlap < 0.0 {
            continue;
        }
        let reach = (ri - 0.5 * overlap) / distance;
        let centre = state.position[i];
        out.push(ContactView {
            sphere: i,
            partner: Some(j),
            force,
            branch,
            point: [0, 1, 2].map(|a| centre[a] - branch[a] * reach),
        });
    }
    Ok(out)
}

/// The fields `lscd run --fields-out` would write for `scene`, from LAMMPS's dumps of it
/// (`atoms`, `contacts`: the dump files' text) written with `clock`: every frame from
/// `average_from` s on is one sample, batches of `batch_duration` s.
pub fn coarse_grain_dumps(
    scene: &Scene,
    atoms: &str,
    contacts: &str,
    clock: DumpClock,
    average_from: f64,
    batch_duration: f64,
) -> Result<FieldAverages, String> {
    let built = build(scene, BuildOptions::default()).map_err(|e| format!("scene: {e}"))?;
    let sim = built.simulation;
    let domain = &scene.domain;
    let period_x = domain.periodic[0].then(|| (domain.min[0], domain.max[0] - domain.min[0]));
    let atom_frames = parse_dump(atoms, &ATOM_COLUMNS).map_err(|e| format!("{ATOMS_DUMP}: {e}"))?;
    let contact_frames =
        parse_dump(contacts, &CONTACT_COLUMNS).map_err(|e| format!("{CONTACTS_DUMP}: {e}"))?;
    let mut average = all_fields_average(
        scene,
        sim.as_ref(),
        average_from,
        Some(1),
        Some(batch_duration),
    )
    .map_err(|e| e.to_string())?;
    let mut used = 0usize;
    for frame in &atom_frames {
        let time = clock.start_time + frame.step as f64 * clock.dt;
        if time < average_from {
            continue;
        }
        let mut state = state_of(sim.state(), frame)?;
        let bodies = pose_bodies(sim.bodies(), &mut state, period_x)
            .map_err(|e| format!("atoms frame at step {}: {e}", frame.step))?;
        let contact_frame = contact_frames
            .iter()
            .find(|c| c.step == frame.step)
            .ok_or_else(|| format!("{CONTACTS_DUMP}: no frame at step {}", frame.step))?;
        let contacts = contacts_of(&state, contact_frame)?;
        let sample = average.grainer().sample(time, &state, &bodies, &contacts);
        average.add(sample);
        used += 1;
    }
    if used == 0 {
        return Err(format!(
            "{ATOMS_DUMP}: no frame at or after t = {average_from} s ({} frames)",
            atom_frames.len()
        ));
    }
    let mut fields = average.averages();
    fields.run = Some(RunInfo::of_scene(scene));
    Ok(fields)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sphere radius of the lattice, m.
    const R: f64 = 0.005;
    /// Lattice sites along x, y, z (spacing 2R, periodic in x).
    const SITES: usize = 4;
    /// Repulsive force of every contact, N.
    const F: f64 = 1.0;

    fn centre(k: usize) -> f64 {
        R + 2.0 * R * k as f64
    }

    fn index(i: usize, j: usize, k: usize) -> usize {
        (i * SITES + j) * SITES + k
    }

    /// A static simple-cubic lattice of touching spheres filling a periodic-x box exactly,
    /// every nearest-neighbour contact (the periodic ones in x too) pushing with F.
    fn lattice() -> (Scene, String, String) {
        let length = 2.0 * R * SITES as f64;
        let mut toml = format!(
            "name = \"lattice\"\n[domain]\nmin = [0, 0, 0]\nmax = [{length}, {length}, {length}]\n\
             periodic = [true, false, false]\ngravity = [0, 0, 0]\n[time]\nuntil = 0.001\n"
        );
        let mut atoms = String::new();
        for i in 0..SITES {
            for j in 0..SITES {
                for k in 0..SITES {
                    let (x, y, z) = (centre(i), centre(j), centre(k));
                    toml.push_str(&format!(
                        "[[sphere]]\ndiameter = {}\nposition = [{x}, {y}, {z}]\n",
                        2.0 * R
                    ));
                    atoms.push_str(&format!(
                        "{} 1 {x} {y} {z} 0 0 0 0 0 0 {R} 0.001\n",
                        index(i, j, k) + 1
                    ));
                }
            }
        }
        let mut pairs = Vec::new();
        for i in 0..SITES {
            for j in 0..SITES {
                for k in 0..SITES {
                    let a = index(i, j, k);
                    // x: the next site, through the periodic boundary for the last one.
                    pairs.push((index((i + 1) % SITES, j, k), a, [2.0 * R, 0.0, 0.0]));
                    if j + 1 < SITES {
                        pairs.push((index(i, j + 1, k), a, [0.0, 2.0 * R, 0.0]));
                    }
                    if k + 1 < SITES {
                        pairs.push((index(i, j, k + 1), a, [0.0, 0.0, 2.0 * R]));
                    }
                }
            }
        }
        let mut contacts = String::new();
        for (first, second, b) in &pairs {
            // Force on the first along the branch (repulsive), all of it normal.
            let f = b.map(|c| c / (2.0 * R) * F);
            contacts.push_str(&format!(
                "{} {} {} {} {} 0 0 0 {} {} {}\n",
                first + 1,
                second + 1,
                f[0],
                f[1],
                f[2],
                b[0],
                b[1],
                b[2]
            ));
        }
        let n = SITES * SITES * SITES;
        let frame = |step: u64, header: &str, count: &str, rows: &str, len: usize| {
            format!(
                "ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF {count}\n{len}\nITEM: BOX BOUNDS pp ff ff\n\
                 0 {length}\n0 {length}\n0 {length}\nITEM: {header}\n{rows}"
            )
        };
        let atoms_dump = [0, 10]
            .map(|s| {
                frame(
                    s,
                    &format!("ATOMS {}", ATOM_COLUMNS.join(" ")),
                    "ATOMS",
                    &atoms,
                    n,
                )
            })
            .concat();
        let contacts_dump = [0, 10]
            .map(|s| {
                frame(
                    s,
                    &format!("ENTRIES {} ", CONTACT_COLUMNS.join(" ")),
                    "ENTRIES",
                    &contacts,
                    pairs.len(),
                )
            })
            .concat();
        let scene = Scene::from_toml(&toml).unwrap_or_else(|e| panic!("{e}"));
        (scene, atoms_dump, contacts_dump)
    }

    #[test]
    fn a_static_lattice_gives_its_exact_fields() {
        let (scene, atoms, contacts) = lattice();
        let clock = DumpClock {
            start_time: 0.0,
            dt: 1e-5,
        };
        let fields = coarse_grain_dumps(&scene, &atoms, &contacts, clock, 0.0, 1e-4)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(fields.samples, 2);
        let phi = fields
            .cell_field("packing_fraction")
            .unwrap_or_else(|| panic!("no packing fraction"));
        // Every cell holds a quarter of a column of spheres: φ = π/6 exactly.
        for (c, v) in phi.value.iter().enumerate() {
            assert!(
                (v - std::f64::consts::PI / 6.0).abs() < 1e-9,
                "cell {c}: φ = {v}"
            );
        }
        // The interior 4 × 4 cells (two lattice periods each way) hold 16 contacts' worth of
        // F·2R per direction in 128 R³: σ_aa = F/(2R)², shear 0.
        let expected = F / (2.0 * R).powi(2);
        let ny = fields.grid.ny();
        for name in ["stress_xx", "stress_yy", "stress_zz", "pressure"] {
            let values = &fields
                .cell_field(name)
                .unwrap_or_else(|| panic!("no {name}"))
                .value;
            let interior: Vec<f64> = (2..6)
                .flat_map(|iz| (2..6).map(move |iy| values[iz * ny + iy]))
                .collect();
            let mean = interior.iter().sum::<f64>() / interior.len() as f64;
            assert!(
                (mean / expected - 1.0).abs() < 1e-9,
                "{name}: {mean} Pa, expected {expected} Pa"
            );
        }
        let tau = &fields
            .cell_field("shear_stress")
            .unwrap_or_else(|| panic!("no shear stress"))
            .value;
        assert!(tau.iter().all(|t| t.abs() < 1e-6 * expected), "{tau:?}");
    }

    #[test]
    fn dumps_that_do_not_fit_the_scene_are_refused() {
        let (scene, atoms, contacts) = lattice();
        let clock = DumpClock {
            start_time: 0.0,
            dt: 1e-5,
        };
        let short: String = atoms.lines().take(20).collect::<Vec<_>>().join("\n");
        let err = coarse_grain_dumps(&scene, &short, &contacts, clock, 0.0, 1e-4)
            .expect_err("a cut atoms dump");
        assert!(err.contains(ATOMS_DUMP), "{err}");
        let wrong = atoms.replacen(" 1 0.005 ", " 2 0.005 ", 1);
        let err = coarse_grain_dumps(&scene, &wrong, &contacts, clock, 0.0, 1e-4)
            .expect_err("a grain dumped as a wall");
        assert!(err.contains("type 2"), "{err}");
        let err = coarse_grain_dumps(&scene, &atoms, &contacts, clock, 1.0, 1e-4)
            .expect_err("nothing in the window");
        assert!(err.contains("no frame at or after"), "{err}");
    }
}
