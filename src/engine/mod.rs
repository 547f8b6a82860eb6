//! TEMPORARY shim until the engine branch lands (replaced wholesale by the merge).
use crate::robot::Model;
use nalgebra::{Isometry3, Unit, Vector3};

#[derive(Debug, Clone)]
pub enum WorldObject {
    Table { top_center: Vector3<f64>, size: Vector3<f64>, friction: f64 },
    Cube { center: Vector3<f64>, size: f64, mass: f64, friction: f64 },
    Wall { point: Vector3<f64>, normal: Unit<Vector3<f64>>, size: [f64; 2], stiffness: Option<f64>, damping: f64, friction: f64 },
}
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct EngineError(String);
pub struct ContactPoint { pub point: Vector3<f64>, pub force: Vector3<f64> }
pub struct RapierWorld;
impl RapierWorld {
    pub fn new(_m: &Model, _b: Isometry3<f64>, _o: &[WorldObject], _dt: f64) -> Result<Self, EngineError> { Err(EngineError("the rapier engine is not merged yet".into())) }
    pub fn set_state(&mut self, _q: &[f64], _qd: &[f64]) {}
    pub fn step(&mut self, _tau: &[f64]) {}
    pub fn q(&self) -> Vec<f64> { Vec::new() }
    pub fn qd(&self) -> Vec<f64> { Vec::new() }
    pub fn contact_force_on_robot(&self) -> Vector3<f64> { Vector3::zeros() }
    pub fn contacts(&self) -> Vec<ContactPoint> { Vec::new() }
    pub fn frame_poses(&self) -> Vec<Isometry3<f64>> { Vec::new() }
    pub fn object_poses(&self) -> Vec<Isometry3<f64>> { Vec::new() }
    pub fn plate_displacement(&self, _i: usize) -> Option<f64> { None }
}
