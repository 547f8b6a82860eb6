//! armlab: manipulator kinematics, dynamics and control against the rapier physics engine.
//!
//! Data flow (see docs/design.md): a scene names a robot (URDF → [`multibody::Model`]), a plant (rapier or
//! analytic), world objects, a controller with its internal model, and a reference. The runner steps
//! the plant with the controller's torque (zero-order hold) and records everything.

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
pub mod lti;
pub mod multibody;
pub mod plant;
pub mod record;
pub mod reference;
pub mod report;
pub mod robot;
pub mod run;
pub mod scene;
pub mod shard;
pub mod sweep;
pub mod task;
pub mod testing;
