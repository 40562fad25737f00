//! The stability guard: stops a run at the first non-finite number, an overlap beyond the allowed
//! fraction of the smaller radius, a jump of the kinetic energy, energy created from nothing (the
//! energy balance) or a sphere that left the domain, and says where and what ([`GuardTrip`], defined beside the
//! [`Simulation`](crate::physics::Simulation) it belongs to).
//! The engine checks after each step.

use super::Engine;
use super::energy::Energies;
use crate::math::{is_finite, norm2};
use crate::physics::contact::TangentialLaw;
use crate::physics::simulation::GuardTrip;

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
            if spheres.is_empty() {
                // Every number is finite, but ½ m v² summed overflowed: name the fastest sphere.
                let (fastest, speed2) = (0..st.len())
                    .map(|i| (i, norm2(st.velocity[i])))
                    .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
                quantity = format!(
                    "kinetic energy (its sum overflowed; the fastest sphere moves at {:.4e} m/s)",
                    speed2.sqrt()
                );
                if !st.is_empty() {
                    spheres.push(self.order.sphere(fastest));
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
