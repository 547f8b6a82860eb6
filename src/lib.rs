//! armlab: manipulator kinematics, dynamics and control against the rapier physics engine.
//!
//! Data flow (see docs/design.md): a scene names a robot (URDF → [`multibody::Model`]), a plant (rapier or
//! analytic), world objects, a controller with its internal model, and a reference. The runner steps
//! the plant with the controller's torque (zero-order hold) and records everything.
//!
//! # Where to start
//!
//! - A robot's model and its dynamics: [`robot::load_urdf`] reads a URDF into a
//!   [`multibody::Model`]; with a [`multibody::Data`] workspace, [`dynamics::rnea()`] gives the
//!   inverse dynamics τ = M(q) q̈ + C(q, q̇) q̇ + g(q) (and [`kinematics`], [`dynamics`] hold the
//!   rest of the generic algorithms).
//! - A simulation: [`scene::Scene::load`] reads and checks a scene file (with `--set`-style
//!   overrides); [`run::RunBuilder`] turns it into a run on either plant, with the scene's law,
//!   one of the caller's, or torques the caller passes step by step.
//! - A control law of one's own: register it in a [`scene::Registry`] (start from
//!   [`scene::Registry::with_builtins`]) with its config type and constructor, then load scenes
//!   with [`scene::Scene::load_with`]; the [`scene::law`] module docs show one end to end.

#![warn(missing_docs)]

pub mod analytic;
pub mod assemble;
pub mod batch;
pub mod cli;
pub mod compare;
pub mod config;
pub mod control;
pub mod dynamics;
pub mod engine;
pub mod files;
pub mod inspect;
pub mod kinematics;
pub mod linearize;
pub mod lti;
pub mod multibody;
pub mod plant;
pub mod random;
pub mod record;
pub mod reference;
pub mod report;
pub mod robot;
pub mod run;
pub mod scene;
pub mod shard;
pub mod stability;
pub mod sweep;
pub mod task;
pub mod testing;
