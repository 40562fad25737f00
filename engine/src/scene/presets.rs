//! Scenes compiled into the binary: the paper's runs (`paper-ar…`), the reduced study that runs
//! on a workstation (`study-ar…`) and a small `demo` cell.
//! Every preset is an ordinary [`Scene`]; `lscd run --preset P --dump-scene` prints it as TOML.

use lsc_shared::scene::{
    Arrangement, CellSpec, Domain, FillSpec, Floor, GenerateSpec, Layout, Material, Scene,
    ShapeSpec, TimeSettings,
};

use super::paper::{
    PAPER_BODIES, PAPER_DIAMETER, PAPER_DURATION, PAPER_SHEAR_VELOCITY, layout_suffix, paper_series,
};

/// A named preset and how it is made.
#[derive(Debug, Clone)]
pub struct Preset {
    /// Name as given to `--preset`.
    pub name: String,
    /// One line saying what it is.
    pub description: String,
    /// The scene.
    pub scene: Scene,
}

/// The paper's shapes as presets: (name suffix, shape): the sphere once (`ar1`: it belongs to
/// both series, so it has no layout in its name), then the overlapping series, then the touching
/// one.
fn paper_shapes() -> Vec<(String, ShapeSpec)> {
    [Layout::Overlapping, Layout::Touching]
        .into_iter()
        .flat_map(|layout| {
            paper_series(layout).into_iter().map(move |shape| {
                let suffix = if shape.subspheres == 1 {
                    format!("ar{}", shape.aspect_ratio)
                } else {
                    format!("ar{}-{}", shape.aspect_ratio, layout_suffix(layout))
                };
                (suffix, shape)
            })
        })
        .fold(Vec::new(), |mut out, (suffix, shape)| {
            if !out.iter().any(|(s, _)| *s == suffix) {
                out.push((suffix, shape));
            }
            out
        })
}

/// The sphere presets' names before they lost their layout (`paper-ar1-overlap`,
/// `study-ar1-touching`, …): still accepted, as the sphere preset of the family.
fn sphere_alias(name: &str) -> Option<String> {
    ["-ar1-overlap", "-ar1-touching"]
        .into_iter()
        .find_map(|old| name.strip_suffix(old))
        .map(|family| format!("{family}-ar1"))
}

/// `AR 5 overlapping (n = 9)`, `AR 1 sphere (n = 1)`: a shape in a preset's description.
fn shape_text(shape: ShapeSpec) -> String {
    let kind = if shape.subspheres == 1 {
        "sphere"
    } else {
        shape.layout.as_str()
    };
    format!(
        "AR {} {kind} (n = {})",
        shape.aspect_ratio, shape.subspheres
    )
}

/// What a shear-cell scene is made of ([`cell_scene`]): the grains, the cell's size, the shear.
#[derive(Debug, Clone, Copy)]
pub struct CellSceneSpec<'a> {
    /// Name of the scene.
    pub name: &'a str,
    /// Shape of the grains.
    pub shape: ShapeSpec,
    /// Number of grains.
    pub count: usize,
    /// Cell length along the periodic x, wall-sphere diameters.
    pub cells_x: usize,
    /// Cell width along y between the side walls, wall-sphere diameters.
    pub cells_y: usize,
    /// Top of the filling region above the floor, m.
    pub fill_height: f64,
    /// Speed difference of the two walls once shear starts, m/s.
    pub shear_velocity: f64,
    /// Simulated end time, s.
    pub until: f64,
    /// Material of the grains and the walls.
    pub material: Material,
}

/// A shear cell of `cells_x` × `cells_y` wall-sphere diameters filled with `count` grains of
/// `shape`, sheared at `shear_velocity` until `until`, on the jittered floor.
pub fn cell_scene(spec: CellSceneSpec) -> Scene {
    let CellSceneSpec {
        name,
        shape,
        count,
        cells_x,
        cells_y,
        fill_height,
        shear_velocity,
        until,
        material,
    } = spec;
    let d = PAPER_DIAMETER;
    let length = cells_x as f64 * d;
    let width = cells_y as f64 * d;
    let wall_height = fill_height + 2.0 * d;
    let domain = Domain {
        min: [0.0, -0.5 * width - 1.5 * d, -1.5 * d],
        max: [length, 0.5 * width + 1.5 * d, wall_height + 12.0 * d],
        periodic: [true, false, false],
        gravity: [0.0, 0.0, -9.81],
    };
    let mut scene = Scene::with_domain(domain);
    scene.name = name.to_string();
    scene.seed = 2024;
    scene.material = material;
    scene.time = TimeSettings {
        until,
        // Free fall from the top of the filling region.
        impact_speed: Some((2.0 * 9.81 * fill_height).sqrt()),
        ..TimeSettings::default()
    };
    scene.cell = Some(CellSpec {
        length,
        width,
        wall_height,
        wall_sphere_diameter: d,
        shear_velocity,
        settle_kinetic_energy: None,
        settle_max_time: 5.0,
        material: "default".into(),
        // Not the square lattice (a scene file's default): its identical hollows template a
        // crystalline first layer of spheres, which sets the band's normal stresses
        // (recordings/floor/README.md).
        floor: Floor::Jittered,
    });
    let region_min = [0.0, -0.5 * width, 0.02 * d];
    let region_max = [length, 0.5 * width, fill_height];
    if shape.subspheres == 1 {
        // Spheres need no rigid-body machinery.
        scene.generated.push(GenerateSpec {
            count,
            diameter: d,
            region_min,
            region_max,
            arrangement: Arrangement::Random,
            velocity: [0.0; 3],
            material: "default".into(),
        });
    } else {
        scene.fills.push(FillSpec {
            count,
            shape,
            equivalent_diameter: d,
            region_min,
            region_max,
            material: "default".into(),
        });
    }
    scene
}

/// Study cell length in x, wall-sphere diameters: a third of the paper's 25 (x is periodic and
/// averaged over, so it sets the statistics per snapshot, not the band).
pub(crate) const STUDY_CELLS_X: usize = 8;
/// Study cell width in y, wall-sphere diameters: the paper's, which shapes the band.
pub(crate) const STUDY_CELLS_Y: usize = 25;
/// Grains of a study run: the paper's grains per unit floor area, so its bed depth (≈ 6–7 d).
pub(crate) const STUDY_BODIES: usize = PAPER_BODIES * STUDY_CELLS_X / STUDY_CELLS_Y;
/// Shear velocity of the study, m/s: 2.6 × the paper's 0.038 m/s, so a steady band in a few
/// seconds of shear; the inertial number in the band stays below about 0.1, the dense regime
/// of the paper's Fig. 7 (the report shows the measured range).
pub(crate) const STUDY_SHEAR_VELOCITY: f64 = 0.1;
/// Simulated end time of a study run, s: filling and settling (≈ 0.3 s for AR 5) and then
/// shear; at V = 0.1 m/s the band has sheared by a strain of about 5 after 2 s, so the study
/// averages from 2.5 s on (`lscd sweep … -- --average-from 2.5`: over two seconds of shear after
/// the walls start, the window holds the last 3.5 s).
pub(crate) const STUDY_DURATION: f64 = 6.0;
/// Height of the study's filling region, paper diameters: the paper fills 30 d over its floor
/// (loose enough for random insertion of every shape); 26 d over the study's floor holds the
/// same grains per floor area at 1.15 × the paper's density per volume (20 d was too dense to
/// insert 1381 AR-5 touching grains).
pub(crate) const STUDY_FILL_HEIGHT: f64 = 26.0;

/// The study presets: one per paper shape of the AR series 1, 2, 3, 5 (both layouts).
pub(crate) const STUDY_ASPECT_RATIOS: [f64; 4] = [1.0, 2.0, 3.0, 5.0];

/// Every preset, the demo first.
pub fn presets() -> Vec<Preset> {
    let mut out = vec![Preset {
        name: "demo".into(),
        description:
            "AR 3 rods (5 overlapping subspheres), 600 bodies in a 10 d x 14 d cell, the paper's \
                      material, V = 0.1 m/s, 10 s: the band forms within minutes"
                .into(),
        scene: cell_scene(CellSceneSpec {
            name: "demo",
            shape: ShapeSpec {
                aspect_ratio: 3.0,
                layout: Layout::Overlapping,
                subspheres: 5,
            },
            count: 600,
            cells_x: 10,
            cells_y: 14,
            fill_height: 14.0 * PAPER_DIAMETER,
            shear_velocity: 0.1,
            until: 10.0,
            material: Material::default(),
        }),
    }];
    for (suffix, shape) in paper_shapes() {
        let name = format!("paper-{suffix}");
        out.push(Preset {
            description: format!(
                "paper run: {PAPER_BODIES} grains, {}, 25 d x 25 d cell, V = {PAPER_SHEAR_VELOCITY} m/s, \
                 {PAPER_DURATION} s (averages 80-100 s)",
                shape_text(shape)
            ),
            scene: cell_scene(CellSceneSpec {
name: &name,
shape,
count: PAPER_BODIES,
cells_x: 25,
cells_y: 25,
fill_height: 30.0 * PAPER_DIAMETER,
shear_velocity: PAPER_SHEAR_VELOCITY,
until: PAPER_DURATION,
material: Material::default(),
}),
            name,
        });
    }
    for (suffix, shape) in paper_shapes() {
        if !STUDY_ASPECT_RATIOS.contains(&shape.aspect_ratio) {
            continue;
        }
        let name = format!("study-{suffix}");
        out.push(Preset {
            description: format!(
                "reduced study: {STUDY_BODIES} grains, {}, {STUDY_CELLS_X} d x {STUDY_CELLS_Y} d cell, \
                 V = {STUDY_SHEAR_VELOCITY} m/s, {STUDY_DURATION} s",
                shape_text(shape)
            ),
            scene: cell_scene(CellSceneSpec {
name: &name,
shape,
count: STUDY_BODIES,
cells_x: STUDY_CELLS_X,
cells_y: STUDY_CELLS_Y,
fill_height: STUDY_FILL_HEIGHT * PAPER_DIAMETER,
shear_velocity: STUDY_SHEAR_VELOCITY,
until: STUDY_DURATION,
material: Material::default(),
}),
            name,
        });
    }
    out
}

/// The preset called `name`, or the list of known names.
/// The sphere presets also answer to their old names with a layout (`paper-ar1-overlap` is
/// `paper-ar1`).
pub fn preset(name: &str) -> Result<Preset, Vec<String>> {
    let all = presets();
    let canonical = sphere_alias(name).unwrap_or_else(|| name.to_string());
    match all.iter().position(|p| p.name == canonical) {
        Some(k) => Ok(all[k].clone()),
        None => Err(all.into_iter().map(|p| p.name).collect()),
    }
}

/// Mobile-sphere steps per second assumed by the wall-time estimate of `lscd presets`: the median
/// of `lscd bench --preset paper-ar5-overlap --steps 2000 --settle 0.4` on this kind of machine
/// (2 threads; the sittings are in `docs/benchmarks.md`).
pub const ESTIMATED_SPHERE_STEPS_PER_SECOND: f64 = 2.2e7;

/// What `lscd presets` shows of a preset.
#[derive(Debug, Clone, Copy)]
pub struct PresetSummary {
    /// Grains (bodies, or spheres in a scene of spheres).
    pub grains: usize,
    /// Mobile spheres (subspheres of all bodies, or the spheres).
    pub spheres: usize,
    /// Kinematic wall spheres of the cell.
    pub wall_spheres: usize,
    /// Time step the preset fills with, s.
    pub dt: f64,
    /// Time step of its shear phase (`dt = "auto"` chooses it again when the walls start), s.
    pub shear_dt: f64,
    /// Estimated wall time of the whole run on this machine, s.
    pub estimated_wall_seconds: f64,
}

/// Grain, sphere and wall counts from the scene's description, and the time step from a copy
/// of the scene with one grain per block (the step depends only on the kinds of contact).
pub fn summarize(scene: &Scene) -> PresetSummary {
    let mut grains = 0;
    let mut spheres = 0;
    for g in &scene.generated {
        grains += g.count;
        spheres += g.count;
    }
    for f in &scene.fills {
        grains += f.count;
        spheres += f.count * f.shape.subspheres;
    }
    grains += scene.bodies.len();
    spheres += scene
        .bodies
        .iter()
        .map(|b| b.shape.subspheres)
        .sum::<usize>();
    spheres += scene.spheres.iter().filter(|s| !s.fixed).count();
    let wall_spheres = scene
        .cell
        .as_ref()
        .map_or(0, |c| super::bodies::CellWallCounts::of(c).total());
    let mut small = scene.clone();
    for g in &mut small.generated {
        g.count = g.count.min(1);
    }
    for f in &mut small.fills {
        f.count = f.count.min(1);
    }
    // The projection assumes `shear_step = "auto"` (the shear phase at its longer step).
    small.time.shear_step = lsc_shared::scene::ShearStep::Auto;
    let built = super::build(&small, super::BuildOptions::default()).ok();
    let dt = built.as_ref().map_or(f64::NAN, |b| b.timestep.dt);
    // The shear phase runs with the step chosen again for the shear (assumed from a quiet bed).
    let shear_dt = match (&built, &scene.cell) {
        (Some(b), Some(cell)) => b.timestep_model.as_ref().map_or(dt, |m| {
            m.shear_phase(0.0, cell.shear_velocity, &b.timestep).dt
        }),
        _ => dt,
    };
    // Settling counted at its upper bound, the rest at the shear step.
    let settle = scene
        .cell
        .as_ref()
        .map_or(0.0, |c| c.settle_max_time.min(scene.time.until));
    let steps = settle / dt + (scene.time.until - settle) / shear_dt;
    PresetSummary {
        grains,
        spheres,
        wall_spheres,
        dt,
        shear_dt,
        estimated_wall_seconds: (spheres + wall_spheres) as f64 * steps
            / ESTIMATED_SPHERE_STEPS_PER_SECOND,
    }
}
