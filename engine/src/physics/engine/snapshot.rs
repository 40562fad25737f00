//! Engine snapshots: the dynamic state a checkpoint or settled state needs to continue a run bit
//! for bit ([`EngineSnapshot`], defined beside the [`Simulation`](crate::physics::Simulation)),
//! and taking and restoring them.

use super::{Engine, PairOutput};
use crate::math::{Vec3, is_finite};
use crate::physics::contact::TangentialLaw;
use crate::physics::simulation::{EngineSnapshot, SNAPSHOT_FORMAT};

impl<T: TangentialLaw> Engine<T> {
    /// The dynamic state, for checkpoints and settled states.
    pub(super) fn take_snapshot(&self) -> EngineSnapshot {
        let st = &self.state;
        let b = &self.bodies;
        let (free_sphere_order, body_order) = self.order_for_snapshot();
        EngineSnapshot {
            format: SNAPSHOT_FORMAT,
            steps: self.steps,
            start_time: self.start_time,
            dt: self.settings.dt,
            position: self.to_scene(&st.position),
            velocity: self.to_scene(&st.velocity),
            omega: self.to_scene(&st.omega),
            force: self.to_scene(&st.force),
            torque: self.to_scene(&st.torque),
            body_position: self.bodies_to_scene(&b.position),
            body_velocity: self.bodies_to_scene(&b.velocity),
            body_orientation: self.bodies_to_scene(&b.orientation),
            body_angular_momentum: self.bodies_to_scene(&b.angular_momentum),
            body_force: self.bodies_to_scene(&b.force),
            body_torque: self.bodies_to_scene(&b.torque),
            free_sphere_order,
            body_order,
            pair_first: self.list.first.clone(),
            pair_second: self.list.second.clone(),
            pair_spring: if T::ACTIVE {
                self.list.history.iter().map(T::stored_force).collect()
            } else {
                Vec::new()
            },
            position_at_build: self.to_scene(&self.list.position_at_build),
            list_builds: self.list.builds,
            plane_spring: if T::ACTIVE {
                let springs: Vec<Vec3> = self.plane_history.iter().map(T::stored_force).collect();
                self.plane_entries_to_scene(&springs)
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
        if !(1..=SNAPSHOT_FORMAT).contains(&s.format) {
            return Err(format!(
                "snapshot format {} is not known here (formats 1 to {SNAPSHOT_FORMAT})",
                s.format
            ));
        }
        let checks = [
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
        // The memory order first (it moves the scene's own per-sphere data), then the dynamic
        // state from scene order into it.
        self.adopt_order(&s.free_sphere_order, &s.body_order)?;
        self.state.position = self.to_slots(&s.position);
        self.state.velocity = self.to_slots(&s.velocity);
        self.state.omega = self.to_slots(&s.omega);
        self.state.force = self.to_slots(&s.force);
        self.state.torque = self.to_slots(&s.torque);
        self.bodies.position = self.bodies_to_slots(&s.body_position);
        self.bodies.velocity = self.bodies_to_slots(&s.body_velocity);
        self.bodies.orientation = self.bodies_to_slots(&s.body_orientation);
        self.bodies.angular_momentum = self.bodies_to_slots(&s.body_angular_momentum);
        self.bodies.force = self.bodies_to_slots(&s.body_force);
        self.bodies.torque = self.bodies_to_slots(&s.body_torque);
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
            self.to_slots(&s.position_at_build),
            s.list_builds,
        );
        self.pair_output = vec![PairOutput::default(); pairs];
        self.pair_touching = vec![0; pairs];
        if T::ACTIVE {
            let springs = self.plane_entries_to_slots(&s.plane_spring);
            for (h, f) in self.plane_history.iter_mut().zip(&springs) {
                *h = T::history_from_force(*f);
            }
        }
        // The plane forces are of this engine's first evaluation, not the snapshot's: let the
        // next pass check every entry and clear what does not touch.
        self.plane_touching.fill(u64::MAX);
        self.steps = s.steps;
        self.start_time = s.start_time;
        self.kinetic_energy = s.kinetic_energy[0];
        self.kinetic_energy_at_check = s.kinetic_energy[1];
        // The snapshot does not carry the energy balance: its next check only records.
        self.balance.reset();
        Ok(())
    }
}
