//! Multisphere bodies and the shear cell in a scene: explicit bodies, random filling with
//! non-overlapping positions and orientations, and the two L-shaped walls of kinematic spheres.

use super::generate::{InsertionGrid, MAX_FAILED_TRIALS, Rng};
use crate::math::{Vec3, add, norm2};
use crate::physics::{BodySet, NewBody, SphereInit, SphereState};
use crate::shape::ShapeTemplate;
use lsc_shared::scene::{CellSpec, Floor, Material, Scene, SceneError, ShapeSpec};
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

/// Deepest a sphere of a [`Floor::Jittered`] floor is lowered, in wall-sphere diameters. Half a
/// diameter keeps the floor closed to the paper's smallest subsphere (0.54 d): see the test
/// `a_jittered_floor_lets_no_small_subsphere_through`.
pub const JITTERED_FLOOR_MAX_DEPTH: f64 = 0.5;

/// The floor's own stream of random numbers (its seed is the scene's seed mixed with this), so
/// that the floor leaves the filling's positions as they were.
const FLOOR_STREAM: u64 = 0x666c_6f6f_7200_0000;

/// Wall spheres of the cell (kinematic, at rest until the walls start), as two groups: the left
/// L (y < 0: half the floor and the side wall at y = −W/2) and the right L. A jittered floor
/// takes its depths from `seed` (the scene's).
pub fn add_cell_walls(
    cell: &CellSpec,
    material: u16,
    seed: u64,
    state: &mut SphereState,
) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
    let max_depth = match cell.floor {
        Floor::Square => 0.0,
        Floor::Jittered => JITTERED_FLOOR_MAX_DEPTH,
    };
    add_walls_with_floor_depth(cell, material, max_depth, seed, state)
}

/// [`add_cell_walls`] with the floor's spheres lowered by up to `max_depth` diameters (0: the
/// square lattice), but for the outermost row of each half.
fn add_walls_with_floor_depth(
    cell: &CellSpec,
    material: u16,
    max_depth: f64,
    seed: u64,
    state: &mut SphereState,
) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
    let d = cell.wall_sphere_diameter;
    let CellWallCounts {
        along_x: nx,
        floor_rows: half_rows,
        wall_rows: nz,
    } = CellWallCounts::of(cell);
    let mut rng = Rng::new(seed ^ FLOOR_STREAM);
    let mut add_side = |state: &mut SphereState, sign: f64| {
        for i in 0..nx {
            let x = (i as f64 + 0.5) * d;
            // Floor: rows of this half, centres half a diameter below z = 0, one diameter apart
            // from the split outwards; where the half width is not a whole number of diameters
            // the outermost row moves in to touch the side wall, so no gap opens in the corner.
            for k in 0..half_rows {
                let y = sign * ((k as f64 + 0.5) * d).min(0.5 * cell.width - 0.5 * d);
                let depth = if max_depth > 0.0 && k + 1 < half_rows {
                    rng.range(0.0, max_depth) * d
                } else {
                    0.0
                };
                state.push(wall_sphere([x, y, -0.5 * d - depth], d, material));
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
        bodies.push(NewBody {
            position: init.position,
            velocity: init.velocity,
            orientation: init.orientation,
            angular_velocity_space: init.angular_velocity,
            mass: t.mass(init.density),
            inertia: moments,
            first_sphere: first,
            offsets: &t.offsets,
        });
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

    /// A cell of `width_in_diameters` × 4 d with walls 10 d high and the given floor.
    fn cell(width_in_diameters: f64, floor: Floor) -> CellSpec {
        let d = 8.55e-3;
        CellSpec {
            length: 4.0 * d,
            width: width_in_diameters * d,
            wall_height: 10.0 * d,
            wall_sphere_diameter: d,
            shear_velocity: 0.0,
            settle_kinetic_energy: None,
            settle_max_time: 1.0,
            material: "default".into(),
            floor,
        }
    }

    /// The widest gap, in wall-sphere diameters, between neighbouring wall spheres of one half
    /// in the y–z section: along the floor and from the outermost floor row to the side wall.
    fn widest_gap(width_in_diameters: f64) -> f64 {
        let cell = cell(width_in_diameters, Floor::Square);
        let d = cell.wall_sphere_diameter;
        let mut state = SphereState::default();
        let (left, _) = add_cell_walls(&cell, 0, 0, &mut state);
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

    /// The paper's smallest subsphere (AR 5 from 9 overlapping spheres), in diameters d_p.
    const SMALLEST_SUBSPHERE: f64 = 0.54;

    /// Points of the horizontal plane through the middle of the floor's depth range (z* = −d/2 −
    /// max_depth d/2), on a grid of pitch d/20 over the floor (|y| ≤ W/2, one period in x), that
    /// the centre of a sphere of `probe` diameters could occupy without touching a wall sphere.
    /// None of them: that plane is closed to the sphere, so it cannot pass the floor (a
    /// sufficient condition: a free point need not open a way through).
    fn free_points_of_the_floor_plane(
        cell: &CellSpec,
        max_depth: f64,
        seed: u64,
        probe: f64,
    ) -> usize {
        let d = cell.wall_sphere_diameter;
        let mut state = SphereState::default();
        add_walls_with_floor_depth(cell, 0, max_depth, seed, &mut state);
        let z_star = -0.5 * d - 0.5 * max_depth * d;
        let reach = 0.5 * d + 0.5 * probe * d;
        // Each wall sphere's disc in that plane, with its images one period along x.
        let discs: Vec<(f64, f64, f64)> = state
            .position
            .iter()
            .filter_map(|p| {
                let r2 = reach * reach - (p[2] - z_star).powi(2);
                (r2 > 0.0).then_some((p[0], p[1], r2))
            })
            .flat_map(|(x, y, r2)| [-1.0, 0.0, 1.0].map(|k| (x + k * cell.length, y, r2)))
            .collect();
        let step = d / 20.0;
        let (nx, ny) = ((cell.length / step) as usize, (cell.width / step) as usize);
        let mut free = 0;
        for i in 0..nx {
            for j in 0..=ny {
                let (x, y) = (i as f64 * step, -0.5 * cell.width + j as f64 * step);
                let covered = discs
                    .iter()
                    .any(|&(cx, cy, r2)| (x - cx).powi(2) + (y - cy).powi(2) <= r2);
                free += usize::from(!covered);
            }
        }
        free
    }

    #[test]
    fn a_jittered_floor_lets_no_small_subsphere_through() {
        for (width, seed) in [(14.0, 1), (25.0, 2024), (25.3, 7), (7.0, 11)] {
            let free = free_points_of_the_floor_plane(
                &cell(width, Floor::Jittered),
                JITTERED_FLOOR_MAX_DEPTH,
                seed,
                SMALLEST_SUBSPHERE,
            );
            assert_eq!(free, 0, "width {width} d, seed {seed}: {free} free points");
        }
    }

    #[test]
    fn the_floor_check_finds_the_holes_of_a_floor_lowered_a_whole_diameter() {
        // Lowered by up to 1.2 d, neighbours' discs in the middle plane no longer meet.
        let free = free_points_of_the_floor_plane(
            &cell(14.0, Floor::Jittered),
            1.2,
            1,
            SMALLEST_SUBSPHERE,
        );
        assert!(
            free > 0,
            "a floor lowered up to 1.2 d should show free points"
        );
    }

    #[test]
    fn a_jittered_floor_is_rough_and_follows_the_scene_seed() {
        let d = 8.55e-3;
        // The heights of the lowered spheres (the outermost rows and the side walls stay).
        let heights = |seed: u64| {
            let mut state = SphereState::default();
            let (left, right) = add_cell_walls(&cell(14.0, Floor::Jittered), 0, seed, &mut state);
            state.position[left.start..right.end]
                .iter()
                .map(|p| p[2])
                .filter(|z| *z < -0.5 * d)
                .collect::<Vec<_>>()
        };
        let a = heights(1);
        let mean = a.iter().sum::<f64>() / a.len() as f64;
        let spread = (a.iter().map(|z| (z - mean).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
        // Uniform depths in 0 … d/2: a spread of d/(4√3) = 0.144 d.
        assert!(
            spread > 0.12 * d && spread < 0.17 * d,
            "spread {:.3} d",
            spread / d
        );
        assert_eq!(a, heights(1), "the same seed builds the same floor");
        assert_ne!(a, heights(2), "another seed builds another floor");
        let mut square = SphereState::default();
        add_cell_walls(&cell(14.0, Floor::Square), 0, 1, &mut square);
        assert!(
            square.position.iter().all(|p| p[2] >= -0.5 * d - 1e-15),
            "the square floor is level"
        );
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
