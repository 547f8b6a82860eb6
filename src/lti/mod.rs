//! Linear time-invariant single-input single-output systems: polynomial transfer functions in s,
//! their composition, poles, damping and the exact step response.
//!
//! Written by hand: the Rust control crates found (`control_systems_torbox`, `au`/`automatica`) are
//! either young and heavy (an egui plotting stack) or unmaintained, and armlab needs only the few
//! operations below. Seed 002's one-joint model built on it is in [`joint_model`]; loops sampled
//! at a control period, with a zero-order hold and a measurement delay, are in [`sampled`]; the
//! `force` law's loop with a delayed, noisy force sensor in [`sampled_force`].

pub mod joint_model;
pub mod poly;
pub mod sampled;
pub mod sampled_force;
pub mod second_order;
pub mod transfer;

pub use poly::Poly;
pub use second_order::{SecondOrderPrediction, StepMetrics};
pub use transfer::{LtiError, Mode, TransferFunction};
