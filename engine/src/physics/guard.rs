//! The stability guard: stops a run at the first non-finite number, an overlap beyond the allowed
//! fraction of the smaller radius, a jump of the kinetic energy, or energy created from nothing
//! (the energy balance), and says where and what.

use std::fmt;

/// Why the guard stopped the run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum GuardTrip {
    /// A position, velocity or angular velocity became NaN or infinite.
    NonFinite {
        /// Step number at which it was seen.
        step: u64,
        /// Simulated time, s.
        time: f64,
        /// Up to 8 offending sphere indices.
        spheres: Vec<usize>,
        /// Which quantity of the first one.
        quantity: String,
    },
    /// Two spheres (or a sphere and a wall) overlap by more than allowed.
    Overlap {
        /// Step number.
        step: u64,
        /// Simulated time, s.
        time: f64,
        /// Sphere index.
        sphere: usize,
        /// Partner: a sphere index, or `None` for a plane wall.
        partner: Option<usize>,
        /// Overlap, m.
        overlap: f64,
        /// Overlap / smaller radius.
        fraction: f64,
        /// Allowed fraction.
        limit: f64,
    },
    /// Kinetic energy grew by more than the allowed factor between two checks.
    EnergyJump {
        /// Step number.
        step: u64,
        /// Simulated time, s.
        time: f64,
        /// Kinetic energy at the previous check, J.
        before: f64,
        /// Kinetic energy now, J.
        after: f64,
        /// Allowed growth factor.
        limit: f64,
        /// Sphere with the largest speed now.
        fastest_sphere: usize,
        /// Its speed, m/s.
        fastest_speed: f64,
    },
    /// The grains' kinetic + gravitational + elastic energy rose between two checks by more than
    /// the moving walls put in, beyond the allowed fraction of the energy in motion and in the
    /// contacts: energy created from nothing (damping and friction only take it out).
    EnergyCreated {
        /// Step number.
        step: u64,
        /// Simulated time, s.
        time: f64,
        /// Step of the previous check.
        since_step: u64,
        /// Energy created: the rise beyond the walls' work, J.
        created: f64,
        /// The energy in motion and in the contacts at the previous check plus the walls'
        /// work, J.
        scale: f64,
        /// Work the walls did on the grains between the checks, J.
        wall_work: f64,
        /// Allowed fraction of `scale`.
        limit: f64,
    },
    /// A mobile sphere left the domain across a non-periodic side by more than its diameter:
    /// it escaped through a gap in the walls (or was flung out), and the run no longer holds
    /// the grains it was set up with.
    LeftDomain {
        /// Step number.
        step: u64,
        /// Simulated time, s.
        time: f64,
        /// Sphere index.
        sphere: usize,
        /// Its centre, m.
        position: [f64; 3],
        /// The axis it left along (0 = x, 1 = y, 2 = z).
        axis: usize,
    },
}

impl fmt::Display for GuardTrip {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        match self {
            GuardTrip::NonFinite {
                step,
                time,
                spheres,
                quantity,
            } => write!(
                f,
                "stability guard: non-finite {quantity} at step {step}, t = {time:.6e} s, spheres {spheres:?}"
            ),
            GuardTrip::Overlap {
                step,
                time,
                sphere,
                partner,
                overlap,
                fraction,
                limit,
            } => {
                let p = match partner {
                    Some(j) => format!("sphere {j}"),
                    None => "a plane wall".to_string(),
                };
                write!(
                    f,
                    "stability guard: overlap {overlap:.4e} m = {:.2} % of the smaller radius (limit {:.1} %) \
                     between sphere {sphere} and {p} at step {step}, t = {time:.6e} s; the time step is too \
                     large or the contacts too soft for this load",
                    100.0 * fraction,
                    100.0 * limit
                )
            }
            GuardTrip::EnergyJump {
                step,
                time,
                before,
                after,
                limit,
                fastest_sphere,
                fastest_speed,
            } => write!(
                f,
                "stability guard: kinetic energy jumped from {before:.4e} J to {after:.4e} J (more than {limit}x) \
                 at step {step}, t = {time:.6e} s; fastest sphere {fastest_sphere} at {fastest_speed:.4e} m/s"
            ),
            GuardTrip::EnergyCreated {
                step,
                time,
                since_step,
                created,
                scale,
                wall_work,
                limit,
            } => write!(
                f,
                "stability guard: {created:.4e} J of energy created from nothing between steps {since_step} and \
                 {step} (t = {time:.6e} s): the kinetic, gravitational and elastic energy rose by that much \
                 beyond the walls' work ({wall_work:.4e} J), {:.0} % of the energy in motion and in the contacts \
                 ({scale:.4e} J; limit {:.0} %); the time step is too large for these contacts",
                100.0 * created / scale.max(f64::MIN_POSITIVE),
                100.0 * limit
            ),
            GuardTrip::LeftDomain {
                step,
                time,
                sphere,
                position,
                axis,
            } => write!(
                f,
                "stability guard: sphere {sphere} left the domain along {} at step {step}, t = {time:.6e} s \
                 (centre [{:.4e}, {:.4e}, {:.4e}] m); a gap in the walls, or a grain flung out",
                ["x", "y", "z"][*axis],
                position[0],
                position[1],
                position[2]
            ),
        }
    }
}
