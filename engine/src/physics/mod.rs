//! The physics engine: sphere state, contact laws, neighbour search, boundaries, integration,
//! time-step selection and the stability guard.

pub mod body;
pub mod boundary;
pub mod contact;
pub mod engine;
pub mod material;
pub mod neighbour;
pub mod parallel;
pub mod simulation;
pub mod state;
pub mod timestep;

pub use body::{BodySet, NewBody};
pub(crate) use boundary::{Periodicity, PlaneWall};
pub(crate) use contact::{Frictionless, MindlinCoulomb};
pub(crate) use engine::Engine;
pub use engine::RENUMBER_MIN_SPHERES;
pub use material::PairCoefficients;
pub(crate) use material::PairTable;
pub(crate) use simulation::EngineSettings;
pub use simulation::{
    ContactView, EngineSnapshot, GuardTrip, OverlapRecord, Simulation, StepStats, bed_speeds,
    end_step,
};
pub use state::{SphereInit, SphereState};
pub use timestep::TimeStepReport;
