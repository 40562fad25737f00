//! The stability guard: stops a run at the first non-finite number, an overlap beyond the allowed
//! fraction of the smaller radius, a jump of the kinetic energy, energy created from nothing (the
//! energy balance) or a sphere that left the domain, and says where and what ([`GuardTrip`]).
//! The engine checks after each step.

use super::Engine;
use super::energy::Energies;
use crate::math::{is_finite, norm2};
use crate::physics::contact::TangentialLaw;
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

impl<T: TangentialLaw> Engine<T> {
    /// Check the state after a step; the trip says where and what.
    pub(super) fn check_guard(&mut self) -> Result<(), GuardTrip> {
        let g = self.settings.guard;
        let step = self.steps;
        let time = self.time();
        if !self.kinetic_energy.is_finite() {
            let st = &self.state;
            let mut spheres = Vec::new();
            let mut quantity = String::new();
            for i in 0..st.len() {
                let bad = [
                    ("position", st.position[i]),
                    ("velocity", st.velocity[i]),
                    ("angular velocity", st.omega[i]),
                    ("force", st.force[i]),
                ]
                .into_iter()
                .find(|(_, v)| !is_finite(*v));
                if let Some((what, _)) = bad {
                    if spheres.is_empty() {
                        quantity = what.to_string();
                    }
                    spheres.push(self.order.sphere(i));
                    if spheres.len() == 8 {
                        break;
                    }
                }
            }
            return Err(GuardTrip::NonFinite {
                step,
                time,
                spheres,
                quantity,
            });
        }
        if self.tally.worst.fraction > g.max_overlap_fraction
            || !self.tally.worst.fraction.is_finite()
        {
            let m = self.tally.worst;
            return Err(GuardTrip::Overlap {
                step,
                time,
                sphere: self.order.sphere(m.sphere),
                partner: m.partner.map(|j| self.order.sphere(j)),
                overlap: m.overlap,
                fraction: m.fraction,
                limit: g.max_overlap_fraction,
            });
        }
        if step.is_multiple_of(g.check_interval as u64) {
            self.check_inside_domain(step, time)?;
            let before = self.kinetic_energy_at_check;
            let after = self.kinetic_energy;
            self.kinetic_energy_at_check = after;
            if after > self.settings.energy_floor && after > g.kinetic_energy_jump * before {
                let st = &self.state;
                let (fastest_sphere, fastest_speed) = (0..st.len())
                    .filter(|&i| !st.kinematic[i])
                    .map(|i| (i, norm2(st.velocity[i]).sqrt()))
                    .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
                return Err(GuardTrip::EnergyJump {
                    step,
                    time,
                    before,
                    after,
                    limit: g.kinetic_energy_jump,
                    fastest_sphere: self.order.sphere(fastest_sphere),
                    fastest_speed,
                });
            }
            self.check_energy_balance(step, time)?;
        }
        Ok(())
    }

    /// The energy balance of a check step (when the passes took the energies): trips when the
    /// energy rose beyond the walls' work by more than the allowed fraction of the energy in
    /// motion and in the contacts, and by more than the rounding of the sums.
    pub(super) fn check_energy_balance(&mut self, step: u64, time: f64) -> Result<(), GuardTrip> {
        if !self.balance_due() {
            return Ok(());
        }
        let now = Energies {
            kinetic: self.kinetic_energy,
            gravitational: self.gravitational_energy,
            elastic: self.elastic_energy,
        };
        let Some(imbalance) = self.balance.check(now, step) else {
            return Ok(());
        };
        self.energy_created_fraction = imbalance.created / imbalance.scale.max(f64::MIN_POSITIVE);
        let limit = self.settings.guard.energy_creation;
        // The gravitational energy is a sum of large terms: its rounding is no creation.
        let rounding = 1e-9 * (now.gravitational.abs() + now.active());
        if imbalance.created > limit * imbalance.scale && imbalance.created > rounding {
            return Err(GuardTrip::EnergyCreated {
                step,
                time,
                since_step: imbalance.since_step,
                created: imbalance.created,
                scale: imbalance.scale,
                wall_work: imbalance.wall_work,
                limit,
            });
        }
        Ok(())
    }

    /// Every mobile sphere within the domain (less its diameter) along the non-periodic axes.
    fn check_inside_domain(&self, step: u64, time: f64) -> Result<(), GuardTrip> {
        let per = self.settings.periodicity;
        let st = &self.state;
        for a in (0..3).filter(|&a| !per.periodic[a]) {
            let (lo, hi) = (per.lo[a], per.lo[a] + per.length[a]);
            let outside = (0..st.len()).find(|&i| {
                let margin = 2.0 * st.radius[i];
                !st.kinematic[i]
                    && (st.position[i][a] < lo - margin || st.position[i][a] > hi + margin)
            });
            if let Some(sphere) = outside {
                return Err(GuardTrip::LeftDomain {
                    step,
                    time,
                    sphere: self.order.sphere(sphere),
                    position: st.position[sphere],
                    axis: a,
                });
            }
        }
        Ok(())
    }
}
