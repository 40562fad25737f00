//! The scene's spheres and planes as the engine takes them: materials by id, the explicit and
//! generated spheres, the plane walls; and a bed listed again sphere by sphere (in a shuffled
//! order for the bench).

use super::generate::{Rng, place_spheres};
use crate::math::norm;
use crate::physics::{PlaneWall, SphereInit, SphereState};
use lsc_shared::scene::{DEFAULT_MATERIAL, Material, Scene, SceneError, TimeStep};

/// Material list with ids: the default one is id 0, then the named ones in key order.
pub(crate) fn material_table(scene: &Scene) -> (Vec<String>, Vec<Material>) {
    let mut names = vec![DEFAULT_MATERIAL.to_string()];
    let mut mats = vec![scene.material];
    for (k, m) in &scene.materials {
        names.push(k.clone());
        mats.push(*m);
    }
    (names, mats)
}

/// Id of the material `name` in `names` (the default, 0, for a name not there).
pub(crate) fn material_id(names: &[String], name: &str) -> u16 {
    names.iter().position(|n| n == name).unwrap_or(0) as u16
}

/// All spheres of the scene in output order: the explicit ones, then each generated block.
pub(crate) fn collect_spheres(
    rng: &mut Rng,
    scene: &Scene,
    names: &[String],
    mats: &[Material],
) -> Result<SphereState, SceneError> {
    let mut state = SphereState::default();
    for s in &scene.spheres {
        let m = material_id(names, &s.material);
        state.push(SphereInit {
            position: s.position,
            velocity: s.velocity,
            omega: s.angular_velocity,
            radius: 0.5 * s.diameter,
            density: mats[m as usize].density,
            material: m,
            kinematic: s.fixed,
        });
    }
    for (b, g) in scene.generated.iter().enumerate() {
        let m = material_id(names, &g.material);
        let centres = place_spheres(g, &state, scene, rng).map_err(|placed| {
            SceneError::new(
                format!("generate[{b}].count"),
                g.count,
                format!(
                    "at most {placed} spheres of diameter {} fit without overlap in that region",
                    g.diameter
                ),
            )
        })?;
        for c in centres {
            state.push(SphereInit {
                position: c,
                velocity: g.velocity,
                omega: [0.0; 3],
                radius: 0.5 * g.diameter,
                density: mats[m as usize].density,
                material: m,
                kinematic: false,
            });
        }
    }
    Ok(state)
}

/// The scene's planes as walls of the engine: unit normals, materials by id.
pub(crate) fn plane_walls(scene: &Scene, names: &[String]) -> Vec<PlaneWall> {
    scene
        .planes
        .iter()
        .map(|p| {
            let n = norm(p.normal);
            PlaneWall {
                point: p.point,
                normal: p.normal.map(|c| c / n),
                velocity: p.velocity,
                material: material_id(names, &p.material),
            }
        })
        .collect()
}

/// Refuse a scene in which nothing moves.
pub(crate) fn require_mobile(state: &SphereState) -> Result<(), SceneError> {
    if state.mobile_count() == 0 {
        return Err(SceneError::new(
            "sphere",
            "no mobile sphere",
            "at least one sphere with fixed = false",
        ));
    }
    Ok(())
}

/// A random (seeded) order of `n` items (Fisher–Yates).
pub fn shuffled_order(n: usize, seed: u64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    let mut rng = Rng::new(seed);
    for i in (1..order.len()).rev() {
        let j = ((rng.uniform() * (i + 1) as f64) as usize).min(i);
        order.swap(i, j);
    }
    order
}

/// `scene` with its spheres replaced by the spheres of `state` listed explicitly, sphere
/// `order[k]` as the k-th, with a fixed step `dt` (s): the same bed as another listing (for the
/// shuffled bench and the test that the engine's memory order hides the listing). The spheres
/// take the material of the scene's first generated bed.
pub fn listed_spheres(scene: &Scene, state: &SphereState, order: &[usize], dt: f64) -> Scene {
    let material = scene
        .generated
        .first()
        .map_or_else(|| "default".to_string(), |g| g.material.clone());
    let mut listed = scene.clone();
    listed.generated.clear();
    listed.spheres = order
        .iter()
        .map(|&i| lsc_shared::scene::SphereSpec {
            diameter: 2.0 * state.radius[i],
            position: state.position[i],
            velocity: state.velocity[i],
            angular_velocity: state.omega[i],
            fixed: state.kinematic[i],
            material: material.clone(),
        })
        .collect();
    listed.time.dt = TimeStep::Fixed(dt);
    listed
}
