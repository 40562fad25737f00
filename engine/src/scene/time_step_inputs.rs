//! What a scene gives the physics' time-step choice ([`crate::physics::timestep`]): the impact
//! speed the step is chosen for (from the scene's motion, raised to the release speed of initial
//! overlaps) and the scene's distinct kinds of contact.

use super::bodies;
use super::spheres::material_table;
use crate::math::{Vec3, norm};
use crate::physics::timestep::{ContactKind, TimeStepModel};
use crate::physics::{BodySet, PairTable, PlaneWall, Simulation, SphereState};
use lsc_shared::scene::{Material, Scene};

/// The default impact speed: the largest of the initial and prescribed speeds and the free-fall
/// speed from the highest starting point down to the box floor (along gravity), m/s ([`super::build`]
/// raises it to the elastic release speed of initial overlaps).
pub(crate) fn default_impact_speed(
    scene: &Scene,
    state: &SphereState,
    planes: &[PlaneWall],
) -> f64 {
    let mut v: f64 = 0.0;
    for i in 0..state.len() {
        v = v.max(norm(state.velocity[i]) + norm(state.omega[i]) * state.radius[i]);
    }
    for p in planes {
        v = v.max(norm(p.velocity));
    }
    let g = norm(scene.domain.gravity);
    if g > 0.0 {
        let down: Vec3 = scene.domain.gravity.map(|c| c / g);
        // Height above the lowest point of the box along gravity.
        let floor = (0..3)
            .map(|a| {
                if down[a] > 0.0 {
                    scene.domain.max[a] * down[a]
                } else {
                    scene.domain.min[a] * down[a]
                }
            })
            .sum::<f64>();
        let mut drop: f64 = 0.0;
        for i in 0..state.len() {
            if !state.kinematic[i] {
                let depth = crate::math::dot(state.position[i], down);
                drop = drop.max(floor - depth);
            }
        }
        v = v.max((2.0 * g * drop.max(0.0)).sqrt());
    }
    if v > 0.0 { v } else { 0.01 }
}

/// Relative speed, m/s, at which the most overlapping initial contact flies apart if its elastic
/// Hertz energy (2/5) ρ ξ^{5/2} all turns into motion: √(2 U / m*). Zero without overlaps.
pub(crate) fn initial_release_speed(scene: &Scene, sim: &dyn Simulation) -> f64 {
    let worst = sim.stats().max_overlap;
    if worst.overlap <= 0.0 {
        return 0.0;
    }
    let (_, mats) = material_table(scene);
    let st = sim.state();
    let bodies = sim.bodies();
    let member_start = sim.member_start();
    // The mass a sphere moves with: its own, its body's, or infinite for a kinematic one.
    let mass = |i: usize| {
        if st.kinematic[i] {
            f64::INFINITY
        } else if i >= member_start {
            let b = bodies.first_sphere.partition_point(|&f| f <= i) - 1;
            bodies.mass[b]
        } else {
            st.mass[i]
        }
    };
    let i = worst.sphere;
    let (m_eff, r_eff, other) = match worst.partner {
        Some(j) => {
            let (mi, mj) = (mass(i), mass(j));
            let m = if mj.is_infinite() {
                mi
            } else if mi.is_infinite() {
                mj
            } else {
                mi * mj / (mi + mj)
            };
            (
                m,
                st.radius[i] * st.radius[j] / (st.radius[i] + st.radius[j]),
                st.material[j],
            )
        }
        None => (mass(i), st.radius[i], st.material[i]),
    };
    let coef = crate::physics::PairCoefficients::new(
        &mats[st.material[i] as usize],
        &mats[other as usize],
    );
    let rho = 4.0 / 3.0 * coef.effective_youngs_modulus * r_eff.sqrt();
    let energy = 0.4 * rho * worst.overlap.powf(2.5);
    (2.0 * energy / m_eff).sqrt()
}

/// The distinct contact kinds of a scene: free and kinematic spheres, and each body's subspheres
/// with the body's effective mass at its tip.
fn contact_kinds(state: &SphereState, bodies: &BodySet) -> Vec<ContactKind> {
    let member_start = bodies.first_sphere.first().copied().unwrap_or(state.len());
    let mut kinds: Vec<ContactKind> = Vec::new();
    let mut add = |k: ContactKind| {
        if !kinds.contains(&k) {
            kinds.push(k);
        }
    };
    for i in 0..member_start {
        add(ContactKind {
            radius: state.radius[i],
            material: state.material[i],
            kinematic: state.kinematic[i],
            mass: state.mass[i],
        });
    }
    for b in 0..bodies.len() {
        let s = bodies.first_sphere[b];
        add(ContactKind {
            radius: state.radius[s],
            material: state.material[s],
            kinematic: false,
            mass: bodies::tip_effective_mass(bodies, b),
        });
    }
    kinds
}

/// The time-step model of a built scene: its spheres and bodies (`state`, `bodies`), `planes`,
/// materials by id (`mats`, `table`) and the scene's `time.steps_per_contact`.
pub(crate) fn time_step_model(
    scene: &Scene,
    state: &SphereState,
    bodies: &BodySet,
    planes: &[PlaneWall],
    mats: &[Material],
    table: &PairTable,
) -> TimeStepModel {
    TimeStepModel::new(
        contact_kinds(state, bodies),
        planes.to_vec(),
        mats.to_vec(),
        table.clone(),
        scene.time.steps_per_contact,
    )
}
