//! A shear-cell scene as a LAMMPS data file and input script, with the contact law mapped as in
//! the collision cross-check ([`PairStyle`]): type 1 the grains (spheres integrated by
//! `nve/sphere`, or multisphere bodies as `fix rigid/small` molecules), types 2 and 3 the left
//! (y < 0) and right wall spheres, frozen (so LAMMPS takes m_eff = the grain's mass) and moved at
//! ∓V/2 along x by `fix move linear` once the settling is over.

use super::dumps::{DUMP_INTERVAL, DumpClock, dump_commands};
use super::lammps::{self, DataSphere, PairStyle};
use lsc_engine::physics::{EngineSnapshot, PairCoefficients};
use lsc_engine::scene::{BuildOptions, build};
use lsc_shared::scene::{Material, Scene};
use std::f64::consts::PI;
use std::fmt::Write as _;

/// File name of the data file in the export directory.
pub const DATA_FILE: &str = "scene.data";
/// File name of the input script in the export directory.
pub const INPUT_FILE: &str = "in.scene";
/// File name of the exported scene (ours) in the export directory, for reading the dumps back.
pub const SCENE_FILE: &str = "scene.toml";

/// The files of an exported scene and what they hold.
#[derive(Debug, Clone)]
pub struct LammpsExport {
    /// The data file ([`DATA_FILE`]).
    pub data: String,
    /// The input script ([`INPUT_FILE`]); `-var settle_steps N -var shear_steps N` override the
    /// lengths of its two runs.
    pub input: String,
    /// Atoms written (grain spheres and wall spheres).
    pub atoms: usize,
    /// Grains (bodies, or spheres in a scene of spheres).
    pub grains: usize,
    /// Time step, s (the engine's for this scene).
    pub dt: f64,
    /// The simulated time of LAMMPS's step 0 and its step, for reading the dumps back
    /// ([`super::dumps`]).
    pub clock: DumpClock,
}

/// The material named `name` in `scene` (`default` is the scene's own).
fn material(scene: &Scene, names: &[String], id: u16) -> Material {
    names
        .get(id as usize)
        .and_then(|n| scene.materials.get(n))
        .copied()
        .unwrap_or(scene.material)
}

/// Export `scene` (a shear cell) as it stands after building, or from `settled` (a snapshot of
/// the same scene written by `lscd run --settled-state`: the walls then move from the first step).
pub fn export(scene: &Scene, settled: Option<&EngineSnapshot>) -> Result<LammpsExport, String> {
    let cell = scene
        .cell
        .as_ref()
        .ok_or("not a shear-cell scene (no [cell])")?;
    if !scene.planes.is_empty() {
        return Err("plane walls are not exported".into());
    }
    let built = build(scene, BuildOptions::default()).map_err(|e| format!("scene: {e}"))?;
    let mut sim = built.simulation;
    if let Some(snapshot) = settled {
        sim.restore(snapshot)
            .map_err(|e| format!("settled state: {e}"))?;
    }
    let dt = sim.dt();
    let st = sim.state();
    let bodies = sim.bodies();
    let member_start = sim.member_start();
    let walls = built.wall_spheres.clone();
    let names = &built.material_names;

    // The grains' mass and material: LAMMPS's damping scales with m_eff, so one pair_coeff per
    // type pair holds only for grains of one mass (and one material).
    let grain_mass: Vec<f64> = if bodies.is_empty() {
        (0..st.len())
            .filter(|&i| !st.kinematic[i])
            .map(|i| st.mass[i])
            .collect()
    } else {
        if (0..member_start).any(|i| !st.kinematic[i]) {
            return Err("free spheres beside multisphere bodies are not exported".into());
        }
        bodies.mass.clone()
    };
    let mass = *grain_mass.first().ok_or("no grains")?;
    if grain_mass.iter().any(|m| (m / mass - 1.0).abs() > 1e-12) {
        return Err(
            "grains of different masses: LAMMPS's viscoelastic damping scales with \
                    m_eff, one pair_coeff per type pair cannot give our law to all pairs"
                .into(),
        );
    }
    let mobile: Vec<usize> = (0..st.len()).filter(|&i| !st.kinematic[i]).collect();
    let grain_material = st.material[mobile[0]];
    if mobile.iter().any(|&i| st.material[i] != grain_material) {
        return Err("grains of several materials are not exported".into());
    }
    if (0..st.len()).any(|i| st.kinematic[i] && !walls.contains(&i)) {
        return Err("kinematic spheres other than the cell's walls are not exported".into());
    }
    let wall_material = walls
        .clone()
        .next()
        .map_or(grain_material, |i| st.material[i]);
    let (g, w) = (
        material(scene, names, grain_material),
        material(scene, names, wall_material),
    );

    let mut spheres = Vec::with_capacity(st.len());
    for i in 0..st.len() {
        let volume = PI / 6.0 * (2.0 * st.radius[i]).powi(3);
        let (kind, molecule, density) = if walls.contains(&i) {
            (if st.position[i][1] < 0.0 { 2 } else { 3 }, 0, w.density)
        } else if i >= member_start {
            let b = bodies.first_sphere.partition_point(|&f| f <= i) - 1;
            let members = bodies.first_sphere[b + 1] - bodies.first_sphere[b];
            (1, b as u64 + 1, mass / members as f64 / volume)
        } else {
            (1, 0, st.mass[i] / volume)
        };
        spheres.push(DataSphere {
            kind,
            molecule,
            diameter: 2.0 * st.radius[i],
            density,
            position: st.position[i],
            velocity: if walls.contains(&i) {
                [0.0; 3]
            } else {
                st.velocity[i]
            },
            omega: if walls.contains(&i) {
                [0.0; 3]
            } else {
                st.omega[i]
            },
        });
    }
    let d = &scene.domain;
    let data = lammps::data_file(&scene.name, &spheres, 3, d.min, d.max);

    let grain_pair = PairStyle::new(&PairCoefficients::new(&g, &g), mass / 2.0);
    let wall_pair = PairStyle::new(&PairCoefficients::new(&g, &w), mass);
    let rigid = !bodies.is_empty();
    let boundary = d.periodic.map(|p| if p { "p" } else { "m" }).join(" ");
    let largest = st.radius.iter().copied().fold(0.0, f64::max);
    let time = sim.stats().time;
    let settle_steps = if settled.is_some() {
        0
    } else {
        (cell.settle_max_time / dt).ceil() as u64
    };
    let shear_steps = ((scene.time.until - time).max(0.0) / dt).ceil() as u64;
    let dump_every = ((DUMP_INTERVAL / dt).round() as u64).max(1);
    let v = cell.shear_velocity;
    let g_norm = (d.gravity.iter().map(|c| c * c).sum::<f64>()).sqrt();

    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Scene \"{}\" written by lscd export --lammps (LAMMPS 29 Sep 2021, packages GRANULAR{}).\n\
         # Our visco-elastic Hertz-Mindlin law in pair_style granular; see docs/lammps.md.\n\
         # {} grains of {mass:.6e} kg, {} wall spheres; t = {time} s at export.",
        scene.name,
        if rigid { " and RIGID" } else { "" },
        grain_mass.len(),
        walls.len(),
    );
    let _ = writeln!(
        s,
        "variable settle_steps index {settle_steps}\nvariable shear_steps index {shear_steps}\n\
         variable dump_every index {dump_every}\n\
         units si\natom_style sphere\natom_modify map array\nboundary {boundary}\nnewton off\n\
         comm_modify vel yes"
    );
    if rigid {
        let _ = writeln!(
            s,
            "fix molecules all property/atom mol ghost yes\n\
             read_data {DATA_FILE} fix molecules NULL Molecules"
        );
    } else {
        let _ = writeln!(s, "read_data {DATA_FILE}");
    }
    let _ = writeln!(
        s,
        "group grains type 1\ngroup left_wall type 2\ngroup right_wall type 3\n\
         group walls type 2 3\n\
         neighbor {:.6e} bin\n\
         neigh_modify delay 0 every 1 check yes exclude type 2 2 exclude type 2 3 exclude type 3 3{}\n\
         pair_style granular\n{}\n{}\n{}\n{}\n{}\n{}",
        0.2 * largest,
        if rigid {
            " exclude molecule/intra grains"
        } else {
            ""
        },
        grain_pair.pair_coeff(1, 1),
        wall_pair.pair_coeff(1, 2),
        wall_pair.pair_coeff(1, 3),
        wall_pair.pair_coeff(2, 2),
        wall_pair.pair_coeff(2, 3),
        wall_pair.pair_coeff(3, 3),
    );
    let _ = writeln!(s, "timestep {dt:.17e}");
    if g_norm > 0.0 {
        let [gx, gy, gz] = d.gravity.map(|c| c / g_norm);
        let _ = writeln!(
            s,
            "fix gravity grains gravity {g_norm:.17e} vector {gx:.17e} {gy:.17e} {gz:.17e}"
        );
    }
    if rigid {
        let _ = writeln!(s, "fix integrate grains rigid/small molecule");
    } else {
        let _ = writeln!(s, "fix integrate grains nve/sphere");
    }
    let _ = writeln!(
        s,
        "fix hold walls freeze\n\
         compute kinetic grains ke\nthermo 100\nthermo_style custom step atoms c_kinetic\n\
         thermo_modify lost error norm no\n\
         run ${{settle_steps}}\n\
         fix left_motion left_wall move linear {:.17e} 0 0\n\
         fix right_motion right_wall move linear {:.17e} 0 0\n\
         {}\n\
         run ${{shear_steps}}",
        -0.5 * v,
        0.5 * v,
        dump_commands()
    );
    Ok(LammpsExport {
        data,
        input: s,
        atoms: spheres.len(),
        grains: grain_mass.len(),
        dt,
        clock: DumpClock {
            start_time: time,
            dt,
        },
    })
}
