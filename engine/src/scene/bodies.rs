//! Multisphere bodies and the shear cell in a scene: explicit bodies, random filling with
//! non-overlapping positions and orientations, and the two L-shaped walls of kinematic spheres.

use super::generate::{InsertionGrid, MAX_FAILED_TRIALS, Rng};
use crate::math::{Vec3, add, norm2};
use crate::physics::{BodySet, SphereInit, SphereState};
use crate::shape::ShapeTemplate;
use lsc_shared::scene::{CellSpec, Material, Scene, SceneError, ShapeSpec};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// A body to add: its template, pose and motion.
struct BodyInit {
    template: ShapeTemplate,
    position: Vec3,
    orientation: [f64; 4],
    velocity: Vec3,
    angular_velocity: Vec3,
    material: u16,
    density: f64,
}

/// Template of a shape, with scene field names in the error.
pub fn template(
    spec: ShapeSpec,
    equivalent_diameter: f64,
    field: &str,
) -> Result<ShapeTemplate, SceneError> {
    ShapeTemplate::new(spec, equivalent_diameter)
        .map_err(|e| SceneError::new(format!("{field}.shape.{}", e.field), e.value, e.allowed))
}

/// Subsphere centres of a body in space.
fn subsphere_centres(t: &ShapeTemplate, position: Vec3, orientation: [f64; 4]) -> Vec<Vec3> {
    let q = UnitQuaternion::new_normalize(Quaternion::new(
        orientation[0],
        orientation[1],
        orientation[2],
        orientation[3],
    ));
    t.offsets
        .iter()
        .map(|o| {
            let r = q.transform_vector(&Vector3::new(o[0], o[1], o[2]));
            add(position, [r.x, r.y, r.z])
        })
        .collect()
}

/// Uniformly random unit quaternion (Shoemake 1992).
fn random_orientation(rng: &mut Rng) -> [f64; 4] {
    let (u1, u2, u3) = (rng.uniform(), rng.uniform(), rng.uniform());
    let tau = 2.0 * std::f64::consts::PI;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    [
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
        b * (tau * u3).cos(),
    ]
}

/// How many wall spheres make up the cell, per half.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CellWallCounts {
    /// Spheres along the periodic length x.
    pub along_x: usize,
    /// Floor rows of each half (the half width in diameters, rounded up).
    pub floor_rows: usize,
    /// Spheres up each side wall.
    pub wall_rows: usize,
}

impl CellWallCounts {
    /// The counts of `cell`.
    pub fn of(cell: &CellSpec) -> Self {
        let d = cell.wall_sphere_diameter;
        Self {
            along_x: (cell.length / d).round() as usize,
            // Rounded up (less a hair for rounding), so a half width of 12.5 d gets 13 rows.
            floor_rows: (cell.width / (2.0 * d) - 1e-9).ceil() as usize,
            wall_rows: (cell.wall_height / d).ceil() as usize,
        }
    }

    /// Wall spheres of both halves.
    pub fn total(&self) -> usize {
        2 * self.along_x * (self.floor_rows + self.wall_rows)
    }
}

/// Wall spheres of the cell (kinematic, at rest until the walls start), as two groups: the left
/// L (y < 0: half the floor and the side wall at y = −W/2) and the right L.
pub fn add_cell_walls(
    cell: &CellSpec,
    material: u16,
    state: &mut SphereState,
) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
    let d = cell.wall_sphere_diameter;
    let CellWallCounts {
        along_x: nx,
        floor_rows: half_rows,
        wall_rows: nz,
    } = CellWallCounts::of(cell);
    let add_side = |state: &mut SphereState, sign: f64| {
        for i in 0..nx {
            let x = (i as f64 + 0.5) * d;
            // Floor: rows of this half, centres half a diameter below z = 0, one diameter apart
            // from the split outwards; where the half width is not a whole number of diameters
            // the outermost row moves in to touch the side wall, so no gap opens in the corner.
            for k in 0..half_rows {
                let y = sign * ((k as f64 + 0.5) * d).min(0.5 * cell.width - 0.5 * d);
                state.push(wall_sphere([x, y, -0.5 * d], d, material));
            }
            // Side wall: centres half a diameter outside y = ±W/2, from the floor up.
            for k in 0..nz {
                let y = sign * (0.5 * cell.width + 0.5 * d);
                state.push(wall_sphere(
                    [x, y, (k as f64 + 0.5) * d - 0.5 * d],
                    d,
                    material,
                ));
            }
        }
    };
    let left_start = state.len();
    add_side(state, -1.0);
    let right_start = state.len();
    add_side(state, 1.0);
    (left_start..right_start, right_start..state.len())
}

fn wall_sphere(position: Vec3, diameter: f64, material: u16) -> SphereInit {
    SphereInit {
        position,
        velocity: [0.0; 3],
        omega: [0.0; 3],
        radius: 0.5 * diameter,
        density: 0.0,
        material,
        kinematic: true,
    }
}

/// Add the scene's explicit bodies and fill blocks to `state` (as its last spheres) and return
/// the body set. `material_id` maps names to ids.
pub fn add_bodies(
    scene: &Scene,
    materials: &[Material],
    material_id: &dyn Fn(&str) -> u16,
    state: &mut SphereState,
    rng: &mut Rng,
) -> Result<BodySet, SceneError> {
    let mut inits = Vec::new();
    for (i, b) in scene.bodies.iter().enumerate() {
        let m = material_id(&b.material);
        inits.push(BodyInit {
            template: template(b.shape, b.equivalent_diameter, &format!("body[{i}]"))?,
            position: b.position,
            orientation: b.orientation,
            velocity: b.velocity,
            angular_velocity: b.angular_velocity,
            material: m,
            density: materials[m as usize].density,
        });
    }
    // Random filling: subsphere overlap checked against everything placed so far.
    let max_radius = state
        .radius
        .iter()
        .cloned()
        .chain(inits.iter().map(|b| 0.5 * b.template.subsphere_diameter))
        .chain(scene.fills.iter().map(|f| f.equivalent_diameter))
        .fold(0.0, f64::max);
    let items = state.len()
        + inits
            .iter()
            .map(|b| b.template.offsets.len())
            .sum::<usize>()
        + scene
            .fills
            .iter()
            .map(|f| f.count.saturating_mul(f.shape.subspheres.max(1)))
            .fold(0usize, usize::saturating_add);
    let mut grid = InsertionGrid::new(scene, 2.0 * max_radius, items);
    for i in 0..state.len() {
        grid.insert(state.position[i], state.radius[i]);
    }
    for b in &inits {
        for c in subsphere_centres(&b.template, b.position, b.orientation) {
            grid.insert(c, 0.5 * b.template.subsphere_diameter);
        }
    }
    for (fi, fill) in scene.fills.iter().enumerate() {
        let field = format!("fill[{fi}]");
        let t = template(fill.shape, fill.equivalent_diameter, &field)?;
        let m = material_id(&fill.material);
        let r = 0.5 * t.subsphere_diameter;
        let reach = 0.5 * t.length;
        let mut lo = [0.0; 3];
        let mut hi = [0.0; 3];
        for a in 0..3 {
            let full_periodic = scene.domain.periodic[a];
            lo[a] = fill.region_min[a] + if full_periodic { 0.0 } else { reach };
            hi[a] = fill.region_max[a] - if full_periodic { 0.0 } else { reach };
            if hi[a] <= lo[a] {
                return Err(SceneError::new(
                    format!("{field}.region_max"),
                    format!("{:?}", fill.region_max),
                    format!(
                        "a region longer than the body ({:.4e} m) on every non-periodic axis",
                        t.length
                    ),
                ));
            }
        }
        let mut placed = 0;
        let mut failed = 0;
        while placed < fill.count {
            if failed == MAX_FAILED_TRIALS {
                return Err(SceneError::new(
                    format!("{field}.count"),
                    fill.count,
                    format!(
                        "at most about {placed} bodies fit without overlap in that region (random insertion)"
                    ),
                ));
            }
            let p = [
                rng.range(lo[0], hi[0]),
                rng.range(lo[1], hi[1]),
                rng.range(lo[2], hi[2]),
            ];
            let q = random_orientation(rng);
            let centres = subsphere_centres(&t, p, q);
            if centres.iter().any(|c| grid.overlaps(*c, r)) {
                failed += 1;
                continue;
            }
            failed = 0;
            for c in &centres {
                grid.insert(*c, r);
            }
            inits.push(BodyInit {
                template: t.clone(),
                position: p,
                orientation: q,
                velocity: [0.0; 3],
                angular_velocity: [0.0; 3],
                material: m,
                density: materials[m as usize].density,
            });
            placed += 1;
        }
    }
    let mut bodies = BodySet::default();
    let member_start = state.len();
    for (b, init) in inits.iter().enumerate() {
        let t = &init.template;
        let first = state.len();
        for c in subsphere_centres(t, init.position, init.orientation) {
            let s = state.push(SphereInit {
                position: c,
                velocity: init.velocity,
                omega: init.angular_velocity,
                radius: 0.5 * t.subsphere_diameter,
                density: init.density,
                material: init.material,
                kinematic: false,
            });
            // Spheres of one body share an id that no other sphere has.
            state.body[s] = (member_start + b) as u32;
        }
        let moments = t.principal_moments(init.density);
        bodies.push(
            init.position,
            init.velocity,
            init.orientation,
            init.angular_velocity,
            t.mass(init.density),
            moments,
            first,
            &t.offsets,
        );
    }
    Ok(bodies)
}

/// Effective mass of a body at its tip for a contact normal across the axis, kg:
/// 1/(1/m + a²/I_t) with a the distance of the outermost subsphere centre from the centre.
pub fn tip_effective_mass(bodies: &BodySet, b: usize) -> f64 {
    let lo = bodies.first_sphere[b] - bodies.first_sphere[0];
    let hi = bodies.first_sphere[b + 1] - bodies.first_sphere[0];
    let arm2 = bodies.offsets[lo..hi]
        .iter()
        .map(|o| norm2(*o))
        .fold(0.0, f64::max);
    1.0 / (1.0 / bodies.mass[b] + arm2 / bodies.inertia[b][1])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The widest gap, in wall-sphere diameters, between neighbouring wall spheres of one half
    /// in the y–z section: along the floor and from the outermost floor row to the side wall.
    fn widest_gap(width_in_diameters: f64) -> f64 {
        let d = 8.55e-3;
        let cell = CellSpec {
            length: 4.0 * d,
            width: width_in_diameters * d,
            wall_height: 10.0 * d,
            wall_sphere_diameter: d,
            shear_velocity: 0.0,
            settle_kinetic_energy: None,
            settle_max_time: 1.0,
            material: "default".into(),
        };
        let mut state = SphereState::default();
        let (left, _) = add_cell_walls(&cell, 0, &mut state);
        // The first slice in x of the left half: its floor rows, then the lowest wall sphere.
        let counts = CellWallCounts::of(&cell);
        let section: Vec<Vec3> = state.position[left]
            .iter()
            .take(counts.floor_rows + 1)
            .copied()
            .collect();
        section
            .windows(2)
            .map(|p| {
                let (dy, dz) = (p[1][1] - p[0][1], p[1][2] - p[0][2]);
                ((dy * dy + dz * dz).sqrt() - d) / d
            })
            .fold(f64::NEG_INFINITY, f64::max)
    }

    #[test]
    fn no_gap_in_the_floor_corner_lets_a_small_subsphere_through() {
        // The smallest subsphere of the paper (AR 5 from 9 overlapping spheres) is 0.54 d_p;
        // a half width of 12.5 d (the paper's 25 d) once left a 0.58 d gap at the side wall.
        for width in [14.0, 25.0, 25.3, 24.6, 7.0] {
            let gap = widest_gap(width);
            assert!(gap < 0.12, "width {width} d: widest gap {gap:.3} d");
        }
    }
}
