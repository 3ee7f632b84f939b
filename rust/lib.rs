//! drillstring — lateral vibration of ultra-deep drill strings.
//!
//! A Cosserat (geometrically exact) rod model of a drill string in a vertical
//! or deviated borehole, after Yu et al., *Petroleum Science* (2026), Section 2, as settled
//! by the project's model contract (docs/model.md): 19 unknowns per station on a
//! staggered grid, Kelvin–Voigt material law, penalty wall contact, kinetic and
//! static (rolling) friction, mass eccentricity, buoyed weight, drilling-fluid
//! torque, top-drive and bit boundary conditions, and the user's disturbances
//! (kicks and pushes).
//!
//! Layout:
//! - [`model`]: the physics (grid, state layout, loads, boundary conditions,
//!   right-hand side). Knows nothing of time integration.
//! - [`integrate`]: the ODE-system and stepper traits, the adaptive
//!   implicit–explicit `ARK3(2)4L[2]SA` (default) with its block-tridiagonal
//!   solver, and Dormand–Prince 5(4). Knows nothing of the model.
//! - [`sample`]: probes and whole-string snapshots through dense output.
//! - [`settle`]: the static settle of a string laid along a deviated hole.
//! - [`simulation`]: model + stepper + sampler, driven in wall-clock chunks.
//! - `python` (feature `python`): the pyo3 bindings, and nothing else.
//!
//! Units are SI throughout (m, s, N, Pa, kg, rad).

pub mod error;
pub mod integrate;
pub mod model;
pub mod sample;
pub mod settings;
pub mod settle;
pub mod simulation;
pub mod testing;

#[cfg(feature = "python")]
mod python;

pub use error::{Error, IntegrationError, Location};
pub use simulation::{Simulation, Stop};

#[cfg(test)]
mod tests;
