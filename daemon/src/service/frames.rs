//! The daemon's state as protocol frames: the running averages packed into the fields slice of
//! the shared catalogue, and the grains as a thinned particles slice.

use lsc_engine::analysis::FieldAverages;
use lsc_engine::analysis::orientation::alignment_angle;
use lsc_engine::physics::Simulation;
use lsc_shared::fields::{CATALOGUE, FieldsLayout, Shape};
use lsc_shared::protocol::{FLOATS_PER_PARTICLE, FieldsHeader, FrameHeader, ParticlesHeader};
use lsc_shared::record::{GrainsSnapshot, RecordedGrain, RecordedSphere};

/// Pack `averages` into a fields slice (catalogue order; NaN where the scene has no such value);
/// `header` carries the frame header to use.
pub fn fields_frame(averages: &FieldAverages, header: FrameHeader) -> (FieldsHeader, Vec<f32>) {
    let grid = &averages.grid;
    let layout = FieldsLayout {
        ny: grid.ny(),
        nz: grid.nz(),
    };
    let mut data = vec![f32::NAN; layout.len()];
    for (slot, edge) in data[layout.y_edges()].iter_mut().zip(&grid.y_edges) {
        *slot = *edge as f32;
    }
    for (slot, edge) in data[layout.z_edges()].iter_mut().zip(&grid.z_edges) {
        *slot = *edge as f32;
    }
    for (i, entry) in CATALOGUE.iter().enumerate() {
        let (values, errors) = layout.entry(i);
        let found = match entry.shape {
            Shape::Cells => averages.cell_field(entry.name),
            Shape::AlongY => averages.y_profile(entry.name),
            Shape::AlongZ => averages.z_profile(entry.name),
            Shape::Scalar => {
                if let Some(s) = averages.scalar(entry.name) {
                    data[values.start] = s.value as f32;
                    data[errors.start] = s.standard_error as f32;
                }
                continue;
            }
        };
        if let Some(f) = found {
            let n = values.len().min(f.value.len());
            for k in 0..n {
                data[values.start + k] = f.value[k] as f32;
                data[errors.start + k] =
                    f.standard_error.get(k).copied().unwrap_or(f64::NAN) as f32;
            }
        }
    }
    let header = FieldsHeader {
        header,
        ny: layout.ny as u32,
        nz: layout.nz as u32,
        samples: averages.samples,
        complete_batches: averages.complete_batches,
        window_from_s: averages.settings.start_time,
        averaged_time_s: averages.averaged_time,
        x_length_m: grid.x_length,
    };
    (header, data)
}

/// Which grains a thinned snapshot holds: the run's grain count, the stride, and (in a scene of
/// spheres) the indices of the mobile spheres that are its grains (empty when the grains are
/// rigid bodies, which are all of `sim.bodies()`).
fn grain_selection(
    sim: &dyn Simulation,
    wall_spheres: &std::ops::Range<usize>,
    max_particles: usize,
) -> (usize, usize, Vec<usize>) {
    let bodies = sim.bodies();
    let st = sim.state();
    let spheres: Vec<usize> = if bodies.is_empty() {
        (0..sim.member_start())
            .filter(|i| !wall_spheres.contains(i) && !st.kinematic[*i])
            .collect()
    } else {
        Vec::new()
    };
    let total = if bodies.is_empty() {
        spheres.len()
    } else {
        bodies.len()
    };
    let stride = total.div_ceil(max_particles.max(1)).max(1);
    (total, stride, spheres)
}

/// The grains of the particles snapshot `particles_frame(sim, wall_spheres, max_particles, …)`
/// (the same grains, the same thinning) with their subspheres, for the recording's `/grains`:
/// each subsphere's centre, radius and velocity as the engine last placed them (v + ω × arm),
/// and each body's long axis and θx. A plain sphere is a grain of one sphere with no axis (NaN).
pub fn grains_frame(
    sim: &dyn Simulation,
    wall_spheres: &std::ops::Range<usize>,
    max_particles: usize,
    header: FrameHeader,
) -> GrainsSnapshot {
    let (total, stride, spheres) = grain_selection(sim, wall_spheres, max_particles);
    let bodies = sim.bodies();
    let st = sim.state();
    let f32x3 = |v: [f64; 3]| v.map(|c| c as f32);
    let sphere = |i: usize| RecordedSphere {
        position: f32x3(st.position[i]),
        radius: st.radius[i] as f32,
        velocity: f32x3(st.velocity[i]),
    };
    let mut snapshot = GrainsSnapshot {
        header,
        total: total as u64,
        stride: stride as u32,
        ..GrainsSnapshot::default()
    };
    if bodies.is_empty() {
        for &i in spheres.iter().step_by(stride) {
            snapshot.grains.push(RecordedGrain {
                id: i as u64,
                axis: [f32::NAN; 3],
                theta_x_rad: f32::NAN,
                sphere_count: 1,
            });
            snapshot.spheres.push(sphere(i));
        }
    } else {
        for b in (0..bodies.len()).step_by(stride) {
            let axis = bodies.axis(b);
            let members = bodies.first_sphere[b]..bodies.first_sphere[b + 1];
            snapshot.grains.push(RecordedGrain {
                id: b as u64,
                axis: f32x3(axis),
                theta_x_rad: alignment_angle(axis).unwrap_or(f64::NAN) as f32,
                sphere_count: members.len() as u32,
            });
            snapshot.spheres.extend(members.map(sphere));
        }
    }
    snapshot
}

/// Grains of `sim` as a particles slice (x, y, z, qw, qx, qy, qz per grain), every `stride`-th
/// grain so that at most `max_particles` are sent. Grains are the rigid bodies, or the mobile
/// spheres (identity orientation) of a scene of spheres; `wall_spheres` are left out.
pub fn particles_frame(
    sim: &dyn Simulation,
    wall_spheres: &std::ops::Range<usize>,
    max_particles: usize,
    header: FrameHeader,
) -> (ParticlesHeader, Vec<f32>) {
    let (total, stride, spheres) = grain_selection(sim, wall_spheres, max_particles);
    let bodies = sim.bodies();
    let st = sim.state();
    let mut data = Vec::with_capacity(FLOATS_PER_PARTICLE * total.div_ceil(stride));
    let mut push = |p: [f64; 3], q: [f64; 4]| {
        data.extend(p.iter().chain(q.iter()).map(|v| *v as f32));
    };
    if bodies.is_empty() {
        for &i in spheres.iter().step_by(stride) {
            push(st.position[i], [1.0, 0.0, 0.0, 0.0]);
        }
    } else {
        for b in (0..bodies.len()).step_by(stride) {
            push(bodies.position[b], bodies.orientation[b]);
        }
    }
    let count = data.len() / FLOATS_PER_PARTICLE;
    (
        ParticlesHeader {
            header,
            total: total as u64,
            count: count as u64,
            stride: stride as u32,
            floats_per_particle: FLOATS_PER_PARTICLE as u32,
        },
        data,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use lsc_engine::scene::{BuildOptions, build, presets};
    use lsc_shared::fields::FieldsFrame;

    #[test]
    fn frames_carry_the_averages_and_thinned_grains() {
        let scene = presets::preset("demo")
            .unwrap_or_else(|known| panic!("demo not in {known:?}"))
            .scene;
        let built = build(&scene, BuildOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        let mut sim = built.simulation;
        let mut avg =
            lsc_engine::analysis::all_fields_average(&scene, sim.as_ref(), 0.0, Some(1), None)
                .unwrap_or_else(|e| panic!("{e}"));
        for _ in 0..3 {
            sim.step().unwrap_or_else(|e| panic!("{e}"));
            assert!(avg.observe(sim.as_ref()));
        }
        let averages = avg.averages();
        let (h, d) = fields_frame(&averages, FrameHeader::new(1, 3, 0.1));
        let frame = FieldsFrame::new(h, d).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(frame.header.samples, 3);
        let phi = averages
            .cell_field("packing_fraction")
            .unwrap_or_else(|| panic!("φ"));
        let got = frame.get("packing_fraction").unwrap_or_else(|| panic!("φ"));
        assert_eq!(got.value.len(), phi.value.len());
        for (a, b) in got.value.iter().zip(&phi.value) {
            assert!(a.to_bits() == (*b as f32).to_bits(), "{a} vs {b}");
        }
        let theta = averages
            .scalar("theta_x_mean")
            .unwrap_or_else(|| panic!("θx"));
        let got = frame.get("theta_x_mean").unwrap_or_else(|| panic!("θx"));
        assert_eq!(got.value[0], theta.value as f32);
        assert_eq!(frame.y_edges()[0], averages.grid.y_edges[0] as f32);

        let (ph, pd) = particles_frame(
            sim.as_ref(),
            &built.wall_spheres,
            100,
            FrameHeader::new(1, 3, 0.1),
        );
        assert_eq!((ph.total, ph.stride, ph.count), (600, 6, 100));
        assert_eq!(pd.len(), 100 * FLOATS_PER_PARTICLE);
        let b = sim.bodies();
        assert_eq!(pd[7], b.position[6][0] as f32, "every 6th grain");
        assert_eq!(pd[3], b.orientation[0][0] as f32);

        let grains = grains_frame(
            sim.as_ref(),
            &built.wall_spheres,
            100,
            FrameHeader::new(1, 3, 0.1),
        );
        assert_eq!((grains.total, grains.stride), (600, 6));
        assert_eq!(grains.grains.len(), 100, "the particles frame's grains");
        let g = grains.grains[1];
        assert_eq!(g.id, 6);
        let members = b.first_sphere[6]..b.first_sphere[7];
        assert_eq!(g.sphere_count as usize, members.len());
        assert!(g.sphere_count > 1, "a rod of several subspheres");
        let before: usize = grains.grains[..1]
            .iter()
            .map(|g| g.sphere_count as usize)
            .sum();
        let st = sim.state();
        let first = grains.spheres[before];
        assert_eq!(first.position[2], st.position[members.start][2] as f32);
        assert_eq!(first.radius, st.radius[members.start] as f32);
        assert_eq!(first.velocity[0], st.velocity[members.start][0] as f32);
        let expected = alignment_angle(b.axis(6)).unwrap_or(f64::NAN) as f32;
        assert_eq!(g.theta_x_rad, expected);
        assert!((0.0..=std::f32::consts::FRAC_PI_2).contains(&g.theta_x_rad));
        let spheres_total: usize = grains.grains.iter().map(|g| g.sphere_count as usize).sum();
        assert_eq!(spheres_total, grains.spheres.len());
    }
}
