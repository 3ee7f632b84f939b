//! Crate tests that span modules: the integrator on problems with known
//! solutions, and the model's static state, contact and friction laws.

mod deviated;
mod disturbance;
mod imex;
mod integrator;
mod physics;
