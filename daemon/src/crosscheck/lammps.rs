//! The LAMMPS side of the cross-check: our visco-elastic Hertz–Mindlin law in the numbers of
//! LAMMPS's `pair_style granular` (29 Sep 2021), the data file of a set of spheres, running `lmp`
//! in a scratch directory and reading its `dump custom` output.

use lsc_engine::math::Vec3;
use lsc_engine::physics::PairCoefficients;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The LAMMPS executable the cross-check runs (Debian package `lammps`).
pub const LMP: &str = "lmp";

/// One type pair of `pair_style granular` that evaluates our law:
/// `hertz/material E η_n0 ν damping viscoelastic tangential mindlin/force NULL x_γt μ limit_damping`.
///
/// LAMMPS computes E* = E/(2(1−ν²)), G* = E/(4(2−ν)(1+ν)) (its `mix_stiffness` of a material with
/// itself), the elastic force (4/3) E* √R* ξ^{3/2}, the normal damping η_n0 · a · m_eff · ξ̇ with
/// a = √(R* ξ), the tangential spring increment 8 G* a v_t dt, the tangential damping
/// x_γt · η_n0 · a · m_eff · v_t and the cap μ |F_n|. Ours is ρ ξ^{3/2} + (3/2) A_n ρ √ξ ξ̇ with
/// ρ = (4/3) E* √R*, i.e. a damping 2 A_n E* a ξ̇, and a tangential damping A_t a v_t; hence
/// η_n0 = 2 A_n E*/m_eff and x_γt = A_t/(2 A_n E*).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairStyle {
    /// Young's modulus given to `hertz/material`, Pa (chosen so that LAMMPS's E* and G* are ours).
    pub youngs_modulus: f64,
    /// Poisson ratio given to `hertz/material` (idem).
    pub poisson_ratio: f64,
    /// η_n0 of `damping viscoelastic`, 1/(m·s).
    pub normal_damping: f64,
    /// x_γt of `tangential mindlin/force`: tangential over normal damping prefactor.
    pub tangential_damping_ratio: f64,
    /// Sliding friction μ.
    pub friction: f64,
}

impl PairStyle {
    /// The LAMMPS numbers of our pair `coef` for a pair of effective mass `effective_mass_kg`
    /// (m/2 for two equal free grains, m for a grain on a kinematic sphere): LAMMPS's viscoelastic
    /// damping scales with m_eff, ours does not, so η_n0 is set per type pair.
    pub fn new(coef: &PairCoefficients, effective_mass_kg: f64) -> Self {
        let (youngs_modulus, poisson_ratio) =
            equivalent_material(coef.effective_youngs_modulus, coef.effective_shear_modulus);
        let viscous = 2.0 * coef.normal_damping * coef.effective_youngs_modulus;
        Self {
            youngs_modulus,
            poisson_ratio,
            normal_damping: viscous / effective_mass_kg,
            tangential_damping_ratio: if viscous > 0.0 {
                coef.tangential_damping / viscous
            } else {
                1.0
            },
            friction: coef.friction,
        }
    }

    /// The `pair_coeff` line for types `i` and `j` (1-based).
    pub fn pair_coeff(&self, i: usize, j: usize) -> String {
        format!(
            "pair_coeff {i} {j} hertz/material {:.17e} {:.17e} {:.17e} damping viscoelastic \
             tangential mindlin/force NULL {:.17e} {:.17e} limit_damping",
            self.youngs_modulus,
            self.normal_damping,
            self.poisson_ratio,
            self.tangential_damping_ratio,
            self.friction
        )
    }
}

/// The (E, ν) of one material whose contact with itself has effective moduli `e_star` and
/// `g_star`, Pa, in LAMMPS's mixing: G*/E* = (1−ν)/(2(2−ν)) fixes ν, then E = 2(1−ν²) E*.
/// A pair of one material gives that material back (to rounding).
pub fn equivalent_material(e_star: f64, g_star: f64) -> (f64, f64) {
    let ratio = g_star / e_star;
    let nu = (4.0 * ratio - 1.0) / (2.0 * ratio - 1.0);
    (2.0 * (1.0 - nu * nu) * e_star, nu)
}

/// One sphere of a LAMMPS data file (`atom_style sphere`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DataSphere {
    /// Atom type (1-based).
    pub kind: usize,
    /// Molecule (rigid body) id, 0 for none; written to a `Molecules` section when any is set.
    pub molecule: u64,
    /// Diameter, m.
    pub diameter: f64,
    /// Density, kg/m³ (LAMMPS sets the mass to π d³ ρ / 6).
    pub density: f64,
    /// Centre, m.
    pub position: Vec3,
    /// Velocity, m/s.
    pub velocity: Vec3,
    /// Angular velocity, rad/s.
    pub omega: Vec3,
}

/// A LAMMPS data file of `spheres` (ids 1…N in order) in the box `[min, max]`, m, with `types`
/// atom types; a `Molecules` section (read with `fix property/atom mol`) when any sphere has one.
pub fn data_file(
    title: &str,
    spheres: &[DataSphere],
    types: usize,
    min: Vec3,
    max: Vec3,
) -> String {
    let mut s = format!(
        "LAMMPS data file: {title}\n\n{} atoms\n{types} atom types\n\n",
        spheres.len()
    );
    for (a, axis) in ["x", "y", "z"].iter().enumerate() {
        let _ = writeln!(s, "{:.17e} {:.17e} {axis}lo {axis}hi", min[a], max[a]);
    }
    s.push_str("\nAtoms # sphere\n\n");
    for (i, p) in spheres.iter().enumerate() {
        let [x, y, z] = p.position;
        let _ = writeln!(
            s,
            "{} {} {:.17e} {:.17e} {x:.17e} {y:.17e} {z:.17e}",
            i + 1,
            p.kind,
            p.diameter,
            p.density
        );
    }
    s.push_str("\nVelocities\n\n");
    for (i, p) in spheres.iter().enumerate() {
        let [vx, vy, vz] = p.velocity;
        let [wx, wy, wz] = p.omega;
        let _ = writeln!(
            s,
            "{} {vx:.17e} {vy:.17e} {vz:.17e} {wx:.17e} {wy:.17e} {wz:.17e}",
            i + 1
        );
    }
    if spheres.iter().any(|p| p.molecule > 0) {
        s.push_str("\nMolecules\n\n");
        for (i, p) in spheres.iter().enumerate() {
            let _ = writeln!(s, "{} {}", i + 1, p.molecule);
        }
    }
    s
}

/// Whether `lmp` is on PATH (the cross-check tests are not run without it).
pub fn lmp_available() -> bool {
    std::env::var_os("PATH")
        .is_some_and(|path| std::env::split_paths(&path).any(|dir| dir.join(LMP).is_file()))
}

/// A scratch directory of its own under the system's temporary directory, removed on drop.
#[derive(Debug)]
pub struct ScratchDir(PathBuf);

impl ScratchDir {
    /// Create a new empty directory named after `label`, the process and a counter.
    pub fn new(label: &str) -> std::io::Result<Self> {
        use std::sync::atomic::{AtomicU64, Ordering};
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("lsc-{label}-{}-{n}", std::process::id()));
        if dir.exists() {
            std::fs::remove_dir_all(&dir)?;
        }
        std::fs::create_dir_all(&dir)?;
        Ok(Self(dir))
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for ScratchDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Run `lmp -in INPUT -log log.lammps -screen none` in `dir`, with `-var NAME VALUE` for each of
/// `vars`; on failure the error carries the last lines of the log (where LAMMPS writes its ERROR
/// line).
pub fn run_lmp(dir: &Path, input: &str, vars: &[(&str, &str)]) -> Result<(), String> {
    let mut command = Command::new(LMP);
    command.args(["-in", input, "-log", "log.lammps", "-screen", "none"]);
    for (name, value) in vars {
        command.args(["-var", name, value]);
    }
    let output = command
        .current_dir(dir)
        .output()
        .map_err(|e| format!("cannot start {LMP}: {e}"))?;
    if output.status.success() {
        return Ok(());
    }
    let log = std::fs::read_to_string(dir.join("log.lammps")).unwrap_or_default();
    let tail: Vec<&str> = log.lines().rev().take(8).collect();
    Err(format!(
        "{LMP} failed ({}): {}{}",
        output.status,
        String::from_utf8_lossy(&output.stderr),
        tail.into_iter().rev().collect::<Vec<_>>().join("\n")
    ))
}

/// The last thermo line's value of column `name` in a LAMMPS log (e.g. `Atoms`), if any.
pub fn last_thermo_value(log: &str, name: &str) -> Option<f64> {
    let mut column = None;
    let mut value = None;
    for line in log.lines() {
        let words: Vec<&str> = line.split_whitespace().collect();
        if words.first() == Some(&"Step") {
            column = words.iter().position(|w| *w == name);
            continue;
        }
        if let Some(c) = column {
            match words.get(c).and_then(|w| w.parse::<f64>().ok()) {
                Some(v) if words[0].parse::<u64>().is_ok() => value = Some(v),
                _ => column = None,
            }
        }
    }
    value
}

/// One snapshot of a `dump custom` file: its step and, per atom sorted by id, the values of the
/// dumped columns.
#[derive(Debug, Clone, PartialEq)]
pub struct DumpFrame {
    /// Time step number.
    pub step: u64,
    /// Rows of the atoms, in the order of the file.
    pub rows: Vec<Vec<f64>>,
}

/// Parse a `dump custom` file whose ATOMS header (or a `dump local` file whose ENTRIES header)
/// names `columns` in this order.
pub fn parse_dump(text: &str, columns: &[&str]) -> Result<Vec<DumpFrame>, String> {
    let mut frames = Vec::new();
    let mut lines = text.lines();
    let mut step = None;
    let mut atoms = 0usize;
    while let Some(line) = lines.next() {
        if line.starts_with("ITEM: TIMESTEP") {
            step = lines.next().and_then(|l| l.trim().parse::<u64>().ok());
        } else if line.starts_with("ITEM: NUMBER OF ATOMS")
            || line.starts_with("ITEM: NUMBER OF ENTRIES")
        {
            atoms = lines
                .next()
                .and_then(|l| l.trim().parse().ok())
                .ok_or("bad atom count in dump")?;
        } else if let Some(header) = line
            .strip_prefix("ITEM: ATOMS")
            .or_else(|| line.strip_prefix("ITEM: ENTRIES"))
        {
            let names: Vec<&str> = header.split_whitespace().collect();
            if names != columns {
                return Err(format!("dump columns {names:?}, expected {columns:?}"));
            }
            let mut rows = Vec::with_capacity(atoms);
            for _ in 0..atoms {
                let row = lines
                    .next()
                    .ok_or("dump ends inside a frame")?
                    .split_whitespace()
                    .map(|w| w.parse::<f64>().map_err(|e| format!("dump value {w}: {e}")))
                    .collect::<Result<Vec<_>, _>>()?;
                if row.len() != columns.len() {
                    return Err(format!("dump row of {} values", row.len()));
                }
                rows.push(row);
            }
            frames.push(DumpFrame {
                step: step.ok_or("dump frame without a step")?,
                rows,
            });
        }
    }
    Ok(frames)
}

#[cfg(test)]
mod tests {
    use super::*;
    use lsc_shared::scene::Material;

    #[test]
    fn one_material_maps_back_to_itself_and_the_damping_to_our_law() {
        let m = Material::default();
        let coef = PairCoefficients::new(&m, &m);
        let style = PairStyle::new(&coef, 2.0e-4);
        assert!((style.youngs_modulus / m.youngs_modulus - 1.0).abs() < 1e-13);
        assert!((style.poisson_ratio - m.poisson_ratio).abs() < 1e-13);
        assert!((style.tangential_damping_ratio - 1.0).abs() < 1e-14);
        // LAMMPS's damping η_n0 a m_eff ξ̇ equals ours (3/2) A_n ρ √ξ ξ̇.
        let (r, xi): (f64, f64) = (2e-3, 1e-5);
        let rho = 4.0 / 3.0 * coef.effective_youngs_modulus * f64::sqrt(r);
        let ours = 1.5 * coef.normal_damping * rho * xi.sqrt();
        let theirs = style.normal_damping * (r * xi).sqrt() * 2.0e-4;
        assert!((theirs / ours - 1.0).abs() < 1e-14);
    }

    #[test]
    fn dump_frames_are_read_by_column() {
        let text = "ITEM: TIMESTEP\n7\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n\
                    0 1\n0 1\n0 1\nITEM: ATOMS id x\n1 0.5\n2 -1e-3\n";
        let frames = parse_dump(text, &["id", "x"]).expect("parses");
        assert_eq!(frames.len(), 1);
        assert_eq!(frames[0].step, 7);
        assert_eq!(frames[0].rows, vec![vec![1.0, 0.5], vec![2.0, -1e-3]]);
        assert!(parse_dump(text, &["id", "y"]).is_err());
    }

    #[test]
    fn the_last_thermo_value_of_a_column_is_found() {
        let log = "Step Atoms KinEng\n0 10 1.0\n100 9 0.5\nLoop time of 1\nStep Atoms\n200 8\n";
        assert_eq!(last_thermo_value(log, "Atoms"), Some(8.0));
        assert_eq!(last_thermo_value(log, "Missing"), None);
    }
}
