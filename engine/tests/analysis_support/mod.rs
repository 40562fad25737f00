//! Helpers shared by the coarse-graining test files (each file uses some of them).
#![allow(dead_code)]

use lsc_engine::analysis::{
    CoarseGrainer, DeriveSettings, Field, Grid, GridSpec, Sample, SamplingOptions,
};
use lsc_engine::physics::{BodySet, ContactView, Simulation, SphereInit, SphereState};
use lsc_engine::scene::{BuildOptions, build};
use lsc_shared::scene::Scene;
use std::f64::consts::PI;

/// Paper particle diameter, m.
pub const D: f64 = 8.55e-3;

/// Volume of a sphere of radius `r` (m), m³.
pub fn sphere_volume(r: f64) -> f64 {
    4.0 / 3.0 * PI * r * r * r
}

/// The grid of `spec`; panics on a refused spec.
pub fn grid(spec: GridSpec) -> Grid {
    spec.build().unwrap_or_else(|e| panic!("grid: {e}"))
}

/// Free spheres (position m, velocity m/s, radius m) of density 850 kg/m³.
pub fn state_of(spheres: &[([f64; 3], [f64; 3], f64)]) -> SphereState {
    let mut s = SphereState::default();
    for &(position, velocity, radius) in spheres {
        s.push(SphereInit {
            position,
            velocity,
            omega: [0.0; 3],
            radius,
            density: 850.0,
            material: 0,
            kinematic: false,
        });
    }
    s
}

/// One sample of `fields` of `state` and `contacts` on `grid`.
pub fn sample(
    grid: Grid,
    fields: &[Field],
    state: &SphereState,
    contacts: &[ContactView],
) -> Sample {
    let g = CoarseGrainer::new(
        grid,
        fields.iter().copied().collect(),
        SamplingOptions::default(),
    );
    g.sample(0.0, state, &BodySet::default(), contacts)
}

/// The fields derived from one sample of `state` and `contacts` on `grid`.
pub fn derive_one(
    grid: Grid,
    fields: &[Field],
    state: &SphereState,
    contacts: &[ContactView],
) -> lsc_engine::analysis::Derived {
    let g = CoarseGrainer::new(
        grid,
        fields.iter().copied().collect(),
        SamplingOptions::default(),
    );
    let s = g.sample(0.0, state, &BodySet::default(), contacts);
    g.derive(
        s.values(),
        &DeriveSettings::for_particles(state, &BodySet::default()),
    )
}

/// The cell field `name` of `d`; panics when it is missing.
pub fn field<'a>(d: &'a lsc_engine::analysis::Derived, name: &str) -> &'a [f64] {
    d.cell_field(name)
        .unwrap_or_else(|| panic!("field {name} missing"))
}

/// A scene from its TOML text; panics on a parse error.
pub fn scene(toml_text: &str) -> Scene {
    toml::from_str(toml_text).unwrap_or_else(|e| panic!("scene: {e}"))
}

/// The built engine of `s`; panics when the scene is refused.
pub fn simulation(s: &Scene) -> Box<dyn Simulation> {
    build(s, BuildOptions::default())
        .unwrap_or_else(|e| panic!("build: {e}"))
        .simulation
}
