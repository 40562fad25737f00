//! The shear cell's schedule: walls at rest while the filling settles, then moving at ∓V/2.

use crate::physics::Simulation;

/// The shear cell's schedule: walls at rest while the filling settles, then moving at ∓V/2.
#[derive(Debug, Clone)]
pub struct ShearSchedule {
    /// Kinematic groups of the left and right wall.
    pub walls: (usize, usize),
    /// Shear velocity V, m/s.
    pub shear_velocity: f64,
    /// Mean kinetic energy per grain below which the filling counts as settled, J.
    pub settle_kinetic_energy: f64,
    /// Latest simulated time to start the walls, s.
    pub settle_max_time: f64,
    /// Number of grains (bodies, or mobile spheres in a scene of spheres).
    pub grains: usize,
    /// Simulated time at which the walls started, once they have.
    pub started_at: Option<f64>,
}

impl ShearSchedule {
    /// Start the walls if the filling has settled (or the time is up); returns true when it
    /// started them now.
    pub fn update(&mut self, sim: &mut dyn Simulation) -> Result<bool, String> {
        if self.started_at.is_some() {
            return Ok(false);
        }
        let stats = sim.stats();
        if self.is_settled(sim) || stats.time >= self.settle_max_time {
            self.set_walls(sim, self.shear_velocity)?;
            self.started_at = Some(stats.time);
            return Ok(true);
        }
        Ok(false)
    }

    /// Step `sim` until the walls start (looked at every 64 steps, as a run does); errors say
    /// why the stepping stopped (a guard trip).
    pub fn settle(&mut self, sim: &mut dyn Simulation) -> Result<(), String> {
        while self.started_at.is_none() {
            sim.step().map_err(|e| e.to_string())?;
            if sim.stats().steps.is_multiple_of(64) {
                self.update(sim)?;
            }
        }
        Ok(())
    }

    /// Whether the filling counts as settled: mean kinetic energy per grain below
    /// `settle_kinetic_energy`.
    pub fn is_settled(&self, sim: &dyn Simulation) -> bool {
        sim.stats().kinetic_energy / (self.grains.max(1) as f64) < self.settle_kinetic_energy
    }

    /// Set the wall speeds for shear velocity `v` (m/s): left −v/2, right +v/2 along x.
    pub fn set_walls(&mut self, sim: &mut dyn Simulation, v: f64) -> Result<(), String> {
        self.shear_velocity = v;
        sim.set_group_velocity(self.walls.0, [-0.5 * v, 0.0, 0.0])?;
        sim.set_group_velocity(self.walls.1, [0.5 * v, 0.0, 0.0])
    }
}
