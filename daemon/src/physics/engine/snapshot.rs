//! Taking and restoring [`EngineSnapshot`]s of an engine.

use super::{Engine, PairOutput};
use crate::math::{Vec3, is_finite};
use crate::physics::contact::TangentialLaw;
use crate::physics::snapshot::{EngineSnapshot, SNAPSHOT_FORMAT};

impl<T: TangentialLaw> Engine<T> {
    /// The dynamic state, for checkpoints and settled states.
    pub(super) fn take_snapshot(&self) -> EngineSnapshot {
        let st = &self.state;
        let b = &self.bodies;
        EngineSnapshot {
            format: SNAPSHOT_FORMAT,
            steps: self.steps,
            start_time: self.start_time,
            dt: self.settings.dt,
            position: st.position.clone(),
            velocity: st.velocity.clone(),
            omega: st.omega.clone(),
            force: st.force.clone(),
            torque: st.torque.clone(),
            body_position: b.position.clone(),
            body_velocity: b.velocity.clone(),
            body_orientation: b.orientation.clone(),
            body_angular_momentum: b.angular_momentum.clone(),
            body_force: b.force.clone(),
            body_torque: b.torque.clone(),
            pair_first: self.list.first.clone(),
            pair_second: self.list.second.clone(),
            pair_spring: if T::ACTIVE {
                self.list.history.iter().map(T::stored_force).collect()
            } else {
                Vec::new()
            },
            position_at_build: self.list.position_at_build.clone(),
            list_builds: self.list.builds,
            plane_spring: if T::ACTIVE {
                self.plane_history.iter().map(T::stored_force).collect()
            } else {
                Vec::new()
            },
            kinetic_energy: [self.kinetic_energy, self.kinetic_energy_at_check],
        }
    }

    /// Continue from a snapshot of the same scene; errors say what does not match.
    pub(super) fn restore_snapshot(&mut self, s: &EngineSnapshot) -> Result<(), String> {
        let n = self.state.len();
        let nb = self.bodies.len();
        let pairs = s.pair_first.len();
        let checks = [
            ("format", s.format as usize, SNAPSHOT_FORMAT as usize),
            ("spheres", s.position.len(), n),
            ("sphere velocities", s.velocity.len(), n),
            ("sphere spins", s.omega.len(), n),
            ("sphere forces", s.force.len(), n),
            ("sphere torques", s.torque.len(), n),
            ("build positions", s.position_at_build.len(), n),
            ("bodies", s.body_position.len(), nb),
            ("body velocities", s.body_velocity.len(), nb),
            ("body orientations", s.body_orientation.len(), nb),
            ("body angular momenta", s.body_angular_momentum.len(), nb),
            ("body forces", s.body_force.len(), nb),
            ("body torques", s.body_torque.len(), nb),
            ("pair partners", s.pair_second.len(), pairs),
            (
                "pair springs",
                s.pair_spring.len(),
                if T::ACTIVE { pairs } else { 0 },
            ),
            (
                "plane springs",
                s.plane_spring.len(),
                if T::ACTIVE {
                    self.plane_history.len()
                } else {
                    0
                },
            ),
        ];
        for (what, got, want) in checks {
            if got != want {
                return Err(format!(
                    "snapshot has {got} {what}, this scene needs {want}"
                ));
            }
        }
        if s.dt != self.settings.dt {
            return Err(format!(
                "snapshot dt = {} s, this scene runs with dt = {} s",
                s.dt, self.settings.dt
            ));
        }
        let mut previous = (0u32, 0u32);
        for (k, (&i, &j)) in s.pair_first.iter().zip(&s.pair_second).enumerate() {
            if i as usize >= n || j as usize >= n || j <= i || (k > 0 && (i, j) <= previous) {
                return Err(format!(
                    "snapshot pair {k} ({i}, {j}) is not a valid row-ordered pair"
                ));
            }
            previous = (i, j);
        }
        let finite = |v: &[Vec3]| v.iter().all(|x| is_finite(*x));
        if !(finite(&s.position)
            && finite(&s.velocity)
            && finite(&s.omega)
            && finite(&s.body_position))
        {
            return Err("snapshot holds non-finite positions or velocities".into());
        }
        let st = &mut self.state;
        st.position.clone_from(&s.position);
        st.velocity.clone_from(&s.velocity);
        st.omega.clone_from(&s.omega);
        st.force.clone_from(&s.force);
        st.torque.clone_from(&s.torque);
        let b = &mut self.bodies;
        b.position.clone_from(&s.body_position);
        b.velocity.clone_from(&s.body_velocity);
        b.orientation.clone_from(&s.body_orientation);
        b.angular_momentum.clone_from(&s.body_angular_momentum);
        b.force.clone_from(&s.body_force);
        b.torque.clone_from(&s.body_torque);
        let history: Vec<T::History> = if T::ACTIVE {
            s.pair_spring
                .iter()
                .map(|f| T::history_from_force(*f))
                .collect()
        } else {
            vec![T::History::default(); pairs]
        };
        self.list.restore(
            n,
            s.pair_first.clone(),
            s.pair_second.clone(),
            history,
            s.position_at_build.clone(),
            s.list_builds,
        );
        self.pair_output = vec![PairOutput::default(); pairs];
        if T::ACTIVE {
            for (h, f) in self.plane_history.iter_mut().zip(&s.plane_spring) {
                *h = T::history_from_force(*f);
            }
        }
        self.steps = s.steps;
        self.start_time = s.start_time;
        self.kinetic_energy = s.kinetic_energy[0];
        self.kinetic_energy_at_check = s.kinetic_energy[1];
        Ok(())
    }
}
