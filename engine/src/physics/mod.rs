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

pub use body::BodySet;
pub use boundary::{Periodicity, PlaneWall};
pub use contact::{Frictionless, MindlinCoulomb, TangentialLaw};
pub use engine::{Engine, EngineSnapshot, GuardTrip, RENUMBER_MIN_SPHERES, SNAPSHOT_FORMAT};
pub use material::{PairCoefficients, PairTable};
pub use simulation::{
    ContactView, EngineSettings, OverlapRecord, Simulation, StepStats, bed_speeds, end_step,
};
pub use state::{SphereInit, SphereState};
pub use timestep::TimeStepReport;
