//! The physics engine: sphere state, contact laws, neighbour search, boundaries, integration,
//! time-step selection and the stability guard (DESIGN §3).

pub mod body;
pub mod boundary;
pub mod contact;
pub mod engine;
pub mod guard;
pub mod material;
pub mod neighbour;
pub mod state;
pub mod timestep;

pub use body::BodySet;
pub use boundary::{Periodicity, PlaneWall};
pub use contact::{Frictionless, MindlinCoulomb, TangentialLaw};
pub use engine::{
    ContactView, Engine, EngineSettings, EngineSnapshot, OverlapRecord, SNAPSHOT_FORMAT,
    Simulation, StepStats,
};
pub use guard::GuardTrip;
pub use material::{PairCoefficients, PairTable};
pub use state::{SphereInit, SphereState};
pub use timestep::TimeStepReport;
