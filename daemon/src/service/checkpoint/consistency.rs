//! The checks of a checkpoint that need the engine its scene builds, made once the snapshot is
//! restored into it: every subsphere where its body's position, orientation and shape put it,
//! and no sphere or body moving so fast that one step would carry it across its own radius.

use lsc_engine::math::Vec3;
use lsc_engine::physics::{EngineSnapshot, Simulation};

/// Largest distance of a subsphere from where its body's pose and shape put it, as a fraction
/// of its radius (the engine places subspheres by that arithmetic each step: only rounding
/// separates them).
pub const MAX_SUBSPHERE_OFFSET_ERROR: f64 = 1e-6;

/// Check the state restored into `sim` from `snapshot` (whose scene ids name the fields):
/// subspheres against their bodies, sphere speeds and body spins against the time step. The
/// error names the field in scene order, its value and what is allowed.
pub fn check_restored(sim: &dyn Simulation, snapshot: &EngineSnapshot) -> Result<(), String> {
    let st = sim.state();
    let bodies = sim.bodies();
    let dt = sim.dt();
    let scene_body = |b: usize| snapshot.body_order.get(b).map_or(b, |&id| id as usize);
    let base = bodies.first_sphere.first().copied().unwrap_or(0);
    for b in 0..bodies.len() {
        let (first, end) = (bodies.first_sphere[b], bodies.first_sphere[b + 1]);
        for k in first..end {
            let expected = add(
                bodies.position[b],
                rotate(bodies.orientation[b], bodies.offsets[k - base]),
            );
            let miss = norm(sub(st.position[k], expected));
            let r = st.radius[k];
            if !within(miss, MAX_SUBSPHERE_OFFSET_ERROR * r) {
                let id = scene_body(b);
                return Err(format!(
                    "snapshot.body_position[{id}] = {:?} and snapshot.body_orientation[{id}] disagree with its subsphere {} (snapshot.position): it lies {miss:e} m from where the body's pose and shape put it; allowed at most {MAX_SUBSPHERE_OFFSET_ERROR:e} of its radius ({r:e} m): a body was moved without its subspheres, or they without it",
                    bodies.position[b],
                    k - first
                ));
            }
        }
        let smallest = (first..end)
            .map(|k| st.radius[k])
            .fold(f64::INFINITY, f64::min);
        let v = norm(bodies.velocity[b]);
        if end > first && !within(v * dt, smallest) {
            let id = scene_body(b);
            return Err(format!(
                "snapshot.body_velocity[{id}] = {:?} m/s: allowed at most its smallest subsphere's radius per step, {:e} m/s at dt = {dt:e} s (faster, the stability guard would trip at once)",
                bodies.velocity[b],
                smallest / dt
            ));
        }
        // ω in the body frame: L / I per principal axis.
        let l = bodies.angular_momentum[b];
        let i = bodies.inertia[b];
        let omega = [l[0] / i[0], l[1] / i[1], l[2] / i[2]];
        let spin = norm(omega);
        if !within(spin * dt, 1.0) {
            let id = scene_body(b);
            return Err(format!(
                "snapshot.body_angular_momentum[{id}] = {l:?} kg m²/s: spins the body at {spin:e} rad/s, allowed at most 1 rad per step ({:e} rad/s at dt = {dt:e} s)",
                1.0 / dt
            ));
        }
    }
    for k in 0..st.len() {
        if st.mass[k] <= 0.0 {
            continue; // kinematic: the walls' velocities are the schedule's, checked with it
        }
        let (v, r) = (norm(st.velocity[k]), st.radius[k]);
        if !within(v * dt, r) {
            return Err(format!(
                "snapshot.velocity (sphere slot {k}) = {:?} m/s: allowed at most its radius per step, {:e} m/s at dt = {dt:e} s (faster, the stability guard would trip at once)",
                st.velocity[k],
                r / dt
            ));
        }
    }
    Ok(())
}

/// `x` at most `limit`; false for NaN.
fn within(x: f64, limit: f64) -> bool {
    x <= limit
}

fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn norm(a: Vec3) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

/// `v` rotated by the unit quaternion `q` = [w, x, y, z] (body frame → space frame).
fn rotate(q: [f64; 4], v: Vec3) -> Vec3 {
    let (w, u) = (q[0], [q[1], q[2], q[3]]);
    let cross = |a: Vec3, b: Vec3| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let t = cross(u, v).map(|x| 2.0 * x);
    let ut = cross(u, t);
    [
        v[0] + w * t[0] + ut[0],
        v[1] + w * t[1] + ut[1],
        v[2] + w * t[2] + ut[2],
    ]
}
