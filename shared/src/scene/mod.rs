//! Scene description: the TOML file a user writes (SI units throughout), its defaults (the paper's
//! Table I) and its validation. Every field is range-checked here, once, so that the engine never
//! sees a value it cannot handle; errors name the field, the value and what is allowed.

use crate::format::{clipped, number};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;

mod validate;
pub use validate::{
    DENSITY_RANGE, LENGTH_RANGE, MAX_END_TIME_S, MAX_GRAVITY_M_S2, MAX_NORMAL_DAMPING_S,
    MAX_SPEED_M_S, YOUNGS_MODULUS_RANGE,
};

/// Name of the material that `[material]` defines and that particles use unless told otherwise.
pub const DEFAULT_MATERIAL: &str = "default";
/// Most named materials a scene may define (ids are 16-bit; the pair table grows as the square).
pub const MAX_NAMED_MATERIALS: usize = 1023;

/// A whole scene: materials, domain, time settings and the particles and walls in it.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Human-readable name (the daemon's default service name); defaults to "scene".
    #[serde(default = "default_scene_name")]
    pub name: String,
    /// Seed of every random choice the scene makes (generated positions); same seed, same scene.
    #[serde(default)]
    pub seed: u64,
    /// The default material (Table I of the paper unless overridden).
    #[serde(default)]
    pub material: Material,
    /// Further named materials that particles and walls may refer to.
    #[serde(default)]
    pub materials: BTreeMap<String, Material>,
    /// Simulation box, periodic axes and gravity.
    pub domain: Domain,
    /// Time step and end time.
    #[serde(default)]
    pub time: TimeSettings,
    /// Neighbour-search settings.
    #[serde(default)]
    pub neighbour: NeighbourSettings,
    /// Stability-guard thresholds.
    #[serde(default)]
    pub guard: GuardSettings,
    /// Explicitly listed spheres, in output order.
    #[serde(default, rename = "sphere", skip_serializing_if = "Vec::is_empty")]
    pub spheres: Vec<SphereSpec>,
    /// Blocks of generated spheres, listed after the explicit ones.
    #[serde(default, rename = "generate", skip_serializing_if = "Vec::is_empty")]
    pub generated: Vec<GenerateSpec>,
    /// Flat rigid walls (infinite planes).
    #[serde(default, rename = "plane", skip_serializing_if = "Vec::is_empty")]
    pub planes: Vec<PlaneSpec>,
    /// Explicitly placed multisphere bodies.
    #[serde(default, rename = "body", skip_serializing_if = "Vec::is_empty")]
    pub bodies: Vec<BodySpec>,
    /// Blocks of bodies inserted at random.
    #[serde(default, rename = "fill", skip_serializing_if = "Vec::is_empty")]
    pub fills: Vec<FillSpec>,
    /// The split-bottom shear cell, if the scene has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell: Option<CellSpec>,
}

fn default_scene_name() -> String {
    "scene".to_string()
}

/// Material constants of one species (paper Table I by default).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct Material {
    /// Young's modulus E, Pa (default 1e7).
    pub youngs_modulus: f64,
    /// Poisson ratio ν, in (−1, 0.5) (default 0.35).
    pub poisson_ratio: f64,
    /// Sliding (Coulomb) friction coefficient μ ≥ 0 (default 0.3); 0 switches tangential forces off.
    pub friction: f64,
    /// Mass density, kg/m³ (default 850).
    pub density: f64,
    /// Normal dissipative constant A_n of the visco-elastic Hertz law, s (default 3e-4); 0 is elastic.
    pub normal_damping: f64,
}

impl Default for Material {
    fn default() -> Self {
        Self {
            youngs_modulus: 1.0e7,
            poisson_ratio: 0.35,
            friction: 0.3,
            density: 850.0,
            normal_damping: 3.0e-4,
        }
    }
}

impl Material {
    /// Shear modulus G = E / (2 (1 + ν)), Pa.
    pub fn shear_modulus(&self) -> f64 {
        self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
    }
}

/// The simulation box: its corners, which axes are periodic, and gravity.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// Lower corner, m.
    #[serde(deserialize_with = "exact_array")]
    pub min: [f64; 3],
    /// Upper corner, m.
    #[serde(deserialize_with = "exact_array")]
    pub max: [f64; 3],
    /// Periodic axes (x, y, z); along a non-periodic axis the box only bounds the neighbour grid.
    #[serde(default)]
    #[serde(deserialize_with = "exact_array")]
    pub periodic: [bool; 3],
    /// Gravitational acceleration, m/s² (default 0, −9.81 along z for the shear cell).
    #[serde(default)]
    #[serde(deserialize_with = "exact_array")]
    pub gravity: [f64; 3],
}

/// How the time step is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeStep {
    /// From the Hertz contact time and the Rayleigh time (see the engine's `timestep` module).
    Auto,
    /// A fixed step, s.
    Fixed(f64),
}

impl Serialize for TimeStep {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            TimeStep::Auto => s.serialize_str("auto"),
            TimeStep::Fixed(dt) => s.serialize_f64(*dt),
        }
    }
}

impl<'de> Deserialize<'de> for TimeStep {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = TimeStep;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("\"auto\" or a time step in seconds")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<TimeStep, E> {
                if v == "auto" {
                    Ok(TimeStep::Auto)
                } else {
                    Err(E::custom(format!(
                        "time.dt = \"{v}\": allowed \"auto\" or a number of seconds"
                    )))
                }
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<TimeStep, E> {
                Ok(TimeStep::Fixed(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<TimeStep, E> {
                Ok(TimeStep::Fixed(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<TimeStep, E> {
                Ok(TimeStep::Fixed(v as f64))
            }
        }
        d.deserialize_any(V)
    }
}

/// Time step, end time and the speed that sets the automatic step.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct TimeSettings {
    /// "auto" or seconds (default "auto").
    pub dt: TimeStep,
    /// Simulated end time, s (default 1.0); `lscd run --until` overrides it.
    pub until: f64,
    /// Largest impact speed expected, m/s; sets the Hertz contact time for dt = "auto". Default:
    /// the largest of the initial speeds, the prescribed speeds and the free-fall speed over the
    /// height the particles start above the box floor.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub impact_speed: Option<f64>,
    /// Steps per elastic Hertz contact time at `impact_speed` that `dt = "auto"` aims for
    /// (default [`DEFAULT_STEPS_PER_CONTACT`]). The damping is first order in dt: the paper's
    /// material rebounds up to 2.5 % low at 50; [`RESTITUTION_STEPS_PER_CONTACT`] keeps
    /// restitution within 0.3 % at every impact speed up to `impact_speed`, for 10 times the
    /// steps (`lscd verify` checks it).
    #[serde(skip_serializing_if = "is_default_steps_per_contact")]
    pub steps_per_contact: f64,
    /// The step of a shear cell once its walls move, with `dt = "auto"`: "filling" (default)
    /// keeps the filling's step; "auto" chooses it again for the settled bed and the shear
    /// speed (longer; `lscd verify time-step-policy` checks what it changes).
    #[serde(skip_serializing_if = "ShearStep::is_filling")]
    pub shear_step: ShearStep,
}

/// Steps per Hertz contact time of `dt = "auto"` unless a scene says otherwise.
pub const DEFAULT_STEPS_PER_CONTACT: f64 = 50.0;

/// Steps per Hertz contact time at which restitution of the paper's material is within 0.3 % of
/// its converged value at every impact speed 0.01–2 m/s, free and fixed partners (the accuracy
/// rule for restitution; `lscd verify` checks it). 10 times the default's cost.
pub const RESTITUTION_STEPS_PER_CONTACT: f64 = 500.0;

/// Allowed range of `time.steps_per_contact`: fewer than 10 steps do not resolve a contact;
/// more than 1e5 only spend time.
pub const STEPS_PER_CONTACT_RANGE: [f64; 2] = [10.0, 1e5];

fn is_default_steps_per_contact(v: &f64) -> bool {
    *v == DEFAULT_STEPS_PER_CONTACT
}

/// The time step of the shear phase (see [`TimeSettings::shear_step`]).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "lowercase")]
pub enum ShearStep {
    /// Keep the filling's step.
    #[default]
    Filling,
    /// Choose the step again when the walls start.
    Auto,
}

impl ShearStep {
    /// True for the default, [`ShearStep::Filling`].
    pub fn is_filling(&self) -> bool {
        *self == Self::Filling
    }
}

impl Default for TimeSettings {
    fn default() -> Self {
        Self {
            dt: TimeStep::Auto,
            until: 1.0,
            impact_speed: None,
            steps_per_contact: DEFAULT_STEPS_PER_CONTACT,
            shear_step: ShearStep::Filling,
        }
    }
}

/// Verlet-list settings.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct NeighbourSettings {
    /// Verlet skin as a fraction of the largest sphere diameter (default 0.1): pairs closer than
    /// the sum of radii plus the skin are listed; the list is rebuilt once any sphere has moved
    /// half the skin. 0.1 lists 2.3 pairs per sphere of the AR-5 cell for 0.43 contacts (0.25:
    /// 6.1) at 382 bytes per sphere (686); its rebuilds are cheap against the pair checks saved
    /// (0.05 and 0.15 were slower).
    pub skin_fraction: f64,
}

impl Default for NeighbourSettings {
    fn default() -> Self {
        Self { skin_fraction: 0.1 }
    }
}

/// Thresholds of the stability guard that stops a run before it produces garbage.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct GuardSettings {
    /// Largest allowed overlap as a fraction of the smaller radius of the pair (default 0.1).
    pub max_overlap_fraction: f64,
    /// Kinetic energy may not grow by more than this factor between two checks (default 10).
    pub kinetic_energy_jump: f64,
    /// Steps between kinetic-energy jump checks and energy balances (default 10).
    pub check_interval: u32,
    /// Largest rise of the grains' kinetic + gravitational + elastic energy between two checks
    /// beyond the work the moving walls did, as a fraction of the energy in motion and in the
    /// contacts (default 0.5; damping and friction only take energy out, so a rise is energy
    /// created by a step too large for its contacts); 0 turns the balance off.
    pub energy_creation: f64,
}

impl Default for GuardSettings {
    fn default() -> Self {
        Self {
            max_overlap_fraction: 0.1,
            kinetic_energy_jump: 10.0,
            check_interval: 10,
            energy_creation: 0.5,
        }
    }
}

/// One explicitly placed sphere.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SphereSpec {
    /// Diameter, m.
    pub diameter: f64,
    /// Centre, m.
    #[serde(deserialize_with = "exact_array")]
    pub position: [f64; 3],
    /// Velocity, m/s; for a fixed sphere its prescribed constant velocity.
    #[serde(default)]
    #[serde(deserialize_with = "exact_array")]
    pub velocity: [f64; 3],
    /// Angular velocity, rad/s; for a fixed sphere its prescribed spin.
    #[serde(default)]
    #[serde(deserialize_with = "exact_array")]
    pub angular_velocity: [f64; 3],
    /// Kinematic (infinitely massive): moves only with its prescribed velocity.
    #[serde(default)]
    pub fixed: bool,
    /// Material name (default "default").
    #[serde(default = "default_material_name")]
    pub material: String,
}

fn default_material_name() -> String {
    DEFAULT_MATERIAL.to_string()
}

/// How generated spheres are placed in their region.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Arrangement {
    /// Random sequential addition: uniform random positions, rejected if they overlap.
    Random,
    /// A simple-cubic lattice of spacing 1.05 d filled layer by layer from the region's bottom,
    /// each centre displaced randomly by up to 2 % of d: a dense start that settles quickly.
    Lattice,
}

/// A block of generated spheres of one size and material.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GenerateSpec {
    /// Number of spheres.
    pub count: usize,
    /// Diameter, m.
    pub diameter: f64,
    /// Lower corner of the region that holds the sphere centres' extents, m.
    #[serde(deserialize_with = "exact_array")]
    pub region_min: [f64; 3],
    /// Upper corner of that region, m.
    #[serde(deserialize_with = "exact_array")]
    pub region_max: [f64; 3],
    /// Placement (default random).
    #[serde(default = "default_arrangement")]
    pub arrangement: Arrangement,
    /// Initial velocity of every generated sphere, m/s.
    #[serde(default)]
    #[serde(deserialize_with = "exact_array")]
    pub velocity: [f64; 3],
    /// Material name (default "default").
    #[serde(default = "default_material_name")]
    pub material: String,
}

fn default_arrangement() -> Arrangement {
    Arrangement::Random
}

/// An infinite flat wall through `point` with unit `normal` pointing into the domain.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlaneSpec {
    /// A point of the plane, m.
    #[serde(deserialize_with = "exact_array")]
    pub point: [f64; 3],
    /// Normal pointing to the side where the particles are (normalised on load).
    #[serde(deserialize_with = "exact_array")]
    pub normal: [f64; 3],
    /// Wall velocity, m/s (in-plane motion drags particles through friction).
    #[serde(default)]
    #[serde(deserialize_with = "exact_array")]
    pub velocity: [f64; 3],
    /// Material name (default "default").
    #[serde(default = "default_material_name")]
    pub material: String,
}

/// How the subspheres of a multisphere shape are arranged along its axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Layout {
    /// Adjacent subspheres overlap: spacing `s = (AR − 1)·d_s / (n − 1) < d_s`.
    Overlapping,
    /// Adjacent subspheres touch at a point: spacing `s = d_s`, so `n = AR`.
    Touching,
}

impl Layout {
    /// Lowercase name, identical to the serde representation.
    pub fn as_str(self) -> &'static str {
        match self {
            Layout::Overlapping => "overlapping",
            Layout::Touching => "touching",
        }
    }
}

impl fmt::Display for Layout {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A multisphere shape before scaling to its volume: n equal collinear subspheres (the daemon's
/// `shape` module checks the combination and computes the exact union volume and inertia).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShapeSpec {
    /// End-to-end length divided by subsphere diameter, in [1, 5].
    pub aspect_ratio: f64,
    /// Touching or overlapping arrangement of the subspheres.
    pub layout: Layout,
    /// Number of subspheres n ≥ 1.
    pub subspheres: usize,
}

/// One explicitly placed rigid multisphere body.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    /// The shape.
    pub shape: ShapeSpec,
    /// Diameter of the sphere of equal volume, m.
    pub equivalent_diameter: f64,
    /// Centre of mass, m.
    #[serde(deserialize_with = "exact_array")]
    pub position: [f64; 3],
    /// Orientation quaternion [w, x, y, z] taking the body axis (x) to space (normalised on load).
    #[serde(default = "identity_quaternion")]
    #[serde(deserialize_with = "exact_array")]
    pub orientation: [f64; 4],
    /// Centre-of-mass velocity, m/s.
    #[serde(default)]
    #[serde(deserialize_with = "exact_array")]
    pub velocity: [f64; 3],
    /// Angular velocity in the space frame, rad/s.
    #[serde(default)]
    #[serde(deserialize_with = "exact_array")]
    pub angular_velocity: [f64; 3],
    /// Material name (default "default").
    #[serde(default = "default_material_name")]
    pub material: String,
}

fn identity_quaternion() -> [f64; 4] {
    [1.0, 0.0, 0.0, 0.0]
}

/// A block of bodies inserted at random non-overlapping positions and orientations.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FillSpec {
    /// Number of bodies.
    pub count: usize,
    /// The shape.
    pub shape: ShapeSpec,
    /// Diameter of the sphere of equal volume, m.
    pub equivalent_diameter: f64,
    /// Lower corner of the region the bodies must lie in, m.
    #[serde(deserialize_with = "exact_array")]
    pub region_min: [f64; 3],
    /// Upper corner of that region, m.
    #[serde(deserialize_with = "exact_array")]
    pub region_max: [f64; 3],
    /// Material name (default "default").
    #[serde(default = "default_material_name")]
    pub material: String,
}

/// The linear split-bottom shear cell: two L-shaped walls of kinematic spheres on a
/// square lattice (the floor's arranged by [`Floor`]), split at y = 0, the left one (y < 0) moving at −V/2 along x, the right one at
/// +V/2; periodic along x; open top. The domain is derived from it.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CellSpec {
    /// Periodic length along x, m (paper: 25 d_p).
    pub length: f64,
    /// Width between the side walls along y, m (paper: 25 d_p).
    pub width: f64,
    /// Height of the side walls above the floor, m.
    pub wall_height: f64,
    /// Diameter and lattice spacing of the wall spheres, m (paper: d_p).
    pub wall_sphere_diameter: f64,
    /// Shear velocity V, m/s: the walls move at ∓V/2 (paper: 0.038).
    pub shear_velocity: f64,
    /// The walls start once the mean kinetic energy per mobile body is below this, J (default
    /// 1e-4 m g d_p of the first body kind: the grains are at rest on the shear scale).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settle_kinetic_energy: Option<f64>,
    /// Start the walls at this simulated time at the latest, even if not settled, s (default 5).
    #[serde(default = "default_settle_max_time")]
    pub settle_max_time: f64,
    /// Material of the wall spheres (default "default").
    #[serde(default = "default_material_name")]
    pub material: String,
    /// How the floor's wall spheres are arranged (default `square`, the lattice of before).
    #[serde(default, skip_serializing_if = "Floor::is_square")]
    pub floor: Floor,
}

/// How the floor of the cell is built from its wall spheres (diameter and pitch d, the paper's
/// d_p). The paper says only that the walls are made of spheres of d_p.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Floor {
    /// A square lattice of pitch d, centres at z = −d/2: every hollow is alike, so a
    /// monodisperse first layer of spheres can settle into it as a crystal.
    #[default]
    Square,
    /// The square lattice with each sphere lowered by a random depth, uniform in 0 … d/2 and
    /// drawn from the scene's seed, but for the outermost row of each half, which stays level
    /// with the side wall: no two hollows alike, so the floor cannot template a crystal, and no
    /// gap lets a sphere of 0.54 d (the paper's smallest subsphere) through.
    Jittered,
}

impl Floor {
    /// Whether this is the square lattice (the default, left out of a written scene).
    pub fn is_square(&self) -> bool {
        *self == Floor::Square
    }
}

fn default_settle_max_time() -> f64 {
    5.0
}

/// A value that is out of range: which field, what it was, what is allowed.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    /// Dotted path of the field, e.g. `sphere[3].diameter`.
    pub field: String,
    /// The offending value as written.
    pub value: String,
    /// What would have been accepted.
    pub allowed: String,
}

impl SceneError {
    /// Build an error for `field` with `value`, saying what is `allowed`.
    pub fn new(
        field: impl Into<String>,
        value: impl fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        Self {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(
            f,
            "{} = {}: allowed {}",
            clipped(&self.field),
            clipped(&self.value),
            self.allowed
        )
    }
}

impl std::error::Error for SceneError {}

/// Deserialize a fixed-size array, refusing extra or missing elements: serde's arrays read N
/// elements and leave the rest unread, so `max = [1, 1, 1, 7, 8]` would pass as `[1, 1, 1]`.
fn exact_array<'de, D, T, const N: usize>(d: D) -> Result<[T; N], D::Error>
where
    D: serde::Deserializer<'de>,
    T: Deserialize<'de>,
{
    let v: Vec<T> = Vec::deserialize(d)?;
    let n = v.len();
    v.try_into().map_err(|_| {
        <D::Error as serde::de::Error>::invalid_length(n, &format!("exactly {N} elements").as_str())
    })
}

impl Scene {
    /// A scene with every optional part at its default and nothing in it but `domain`; build
    /// scenes in code as `Scene { spheres, ..Scene::with_domain(domain) }`.
    pub fn with_domain(domain: Domain) -> Self {
        Self {
            name: default_scene_name(),
            seed: 0,
            material: Material::default(),
            materials: BTreeMap::new(),
            domain,
            time: TimeSettings::default(),
            neighbour: NeighbourSettings::default(),
            guard: GuardSettings::default(),
            spheres: Vec::new(),
            generated: Vec::new(),
            planes: Vec::new(),
            bodies: Vec::new(),
            fills: Vec::new(),
            cell: None,
        }
    }

    /// Parse a scene from TOML text and validate it; unknown keys are rejected.
    pub fn from_toml(text: &str) -> Result<Self, String> {
        let scene: Scene = toml::from_str(text).map_err(|e| e.to_string())?;
        scene.validate().map_err(|e| e.to_string())?;
        Ok(scene)
    }

    /// The scene as TOML text (what `--dump-scene` prints).
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).unwrap_or_else(|e| format!("# could not serialise: {e}\n"))
    }

    /// All materials by name, the default one included.
    pub fn material_named(&self, name: &str) -> Option<&Material> {
        if name == DEFAULT_MATERIAL {
            Some(&self.material)
        } else {
            self.materials.get(name)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = "[domain]\nmin = [0, 0, 0]\nmax = [1, 1, 1]\n";

    #[test]
    fn arrays_of_the_wrong_length_are_refused() {
        let scene =
            |domain: &str| format!("name = \"x\"\n[domain]\n{domain}\n[time]\nuntil = 0.001\n");
        let ok = scene("min = [0.0, 0.0, 0.0]\nmax = [0.1, 0.1, 0.1]");
        assert!(Scene::from_toml(&ok).is_ok());
        for bad in [
            "min = [0.0, 0.0, 0.0]\nmax = [1.0, 1.0, 1.0, 7.0, 8.0]",
            "min = [0.0, 0.0]\nmax = [0.1, 0.1, 0.1]",
            "min = [0.0, 0.0, 0.0]\nmax = [0.1, 0.1, 0.1]\ngravity = [0.0, 0.0, -9.81, \"junk\"]",
            "min = [0.0, 0.0, 0.0]\nmax = [0.1, 0.1, 0.1]\nperiodic = [true, false, false, true]",
        ] {
            let e = Scene::from_toml(&scene(bad)).unwrap_err();
            assert!(
                e.contains("exactly 3 elements") || e.contains("junk"),
                "{bad}: {e}"
            );
        }
    }

    #[test]
    fn defaults_are_the_papers_table_one() {
        let s = Scene::from_toml(MINIMAL).unwrap();
        assert_eq!(s.material.youngs_modulus, 1.0e7);
        assert_eq!(s.material.poisson_ratio, 0.35);
        assert_eq!(s.material.friction, 0.3);
        assert_eq!(s.material.density, 850.0);
        assert_eq!(s.material.normal_damping, 3.0e-4);
        assert_eq!(s.time.dt, TimeStep::Auto);
    }

    #[test]
    fn unknown_key_is_rejected_with_its_name() {
        let e = Scene::from_toml(&format!("{MINIMAL}[material]\nyoungs = 3\n")).unwrap_err();
        assert!(e.contains("youngs"), "{e}");
    }

    #[test]
    fn poisson_ratio_out_of_range_names_field_value_and_range() {
        let e =
            Scene::from_toml(&format!("{MINIMAL}[material]\npoisson_ratio = 0.5\n")).unwrap_err();
        assert!(e.contains("material.poisson_ratio = 0.5"), "{e}");
        assert!(e.contains("(-1, 0.5)"), "{e}");
    }

    #[test]
    fn non_positive_modulus_and_diameter_are_rejected() {
        let e =
            Scene::from_toml(&format!("{MINIMAL}[material]\nyoungs_modulus = 0\n")).unwrap_err();
        assert!(e.contains("material.youngs_modulus = 0"), "{e}");
        let e = Scene::from_toml(&format!(
            "{MINIMAL}[[sphere]]\ndiameter = -1\nposition = [0.5, 0.5, 0.5]\n"
        ))
        .unwrap_err();
        assert!(e.contains("sphere[0].diameter = -1"), "{e}");
    }

    #[test]
    fn steps_per_contact_defaults_to_fifty_and_is_bounded() {
        let s = Scene::from_toml(MINIMAL).unwrap();
        assert_eq!(s.time.steps_per_contact, DEFAULT_STEPS_PER_CONTACT);
        // The default is not written back, so dumped scenes stay as they were.
        assert!(!s.to_toml().contains("steps_per_contact"));
        let s = Scene::from_toml(&format!("{MINIMAL}[time]\nsteps_per_contact = 500\n")).unwrap();
        assert_eq!(s.time.steps_per_contact, RESTITUTION_STEPS_PER_CONTACT);
        for bad in ["5", "1e6", "nan"] {
            let e = Scene::from_toml(&format!("{MINIMAL}[time]\nsteps_per_contact = {bad}\n"))
                .unwrap_err();
            assert!(e.contains("time.steps_per_contact"), "{bad}: {e}");
            assert!(e.contains("from 10 to 100000"), "{bad}: {e}");
        }
    }

    #[test]
    fn dt_accepts_auto_or_seconds_only() {
        let s = Scene::from_toml(&format!("{MINIMAL}[time]\ndt = 1e-5\n")).unwrap();
        assert_eq!(s.time.dt, TimeStep::Fixed(1e-5));
        let e = Scene::from_toml(&format!("{MINIMAL}[time]\ndt = \"fast\"\n")).unwrap_err();
        assert!(e.contains("time.dt"), "{e}");
        let e = Scene::from_toml(&format!("{MINIMAL}[time]\ndt = -1.0\n")).unwrap_err();
        assert!(e.contains("time.dt = -1"), "{e}");
    }

    #[test]
    fn unknown_material_name_lists_the_known_ones() {
        let e = Scene::from_toml(&format!(
            "{MINIMAL}[[sphere]]\ndiameter = 0.1\nposition = [0.5, 0.5, 0.5]\nmaterial = \"steel\"\n"
        ))
        .unwrap_err();
        assert!(e.contains("sphere[0].material = \"steel\""), "{e}");
        assert!(e.contains("default"), "{e}");
    }

    #[test]
    fn round_trips_through_toml() {
        let text = format!(
            "{MINIMAL}[[sphere]]\ndiameter = 0.1\nposition = [0.5, 0.5, 0.5]\n[[plane]]\npoint = [0, 0, 0]\nnormal = [0, 0, 1]\n"
        );
        let s = Scene::from_toml(&text).unwrap();
        let again = Scene::from_toml(&s.to_toml()).unwrap();
        assert_eq!(s, again);
    }
}
