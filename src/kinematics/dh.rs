//! Denavit–Hartenberg tables as data and their forward kinematics. The seeds' tables, rewritten in
//! armlab's joint conventions (positive joint directions and zero positions of our URDFs), are
//! with their robots in [`crate::analytic`] (`dh_table`).
//!
//! Two conventions:
//! - standard (Spong, Siciliano; seeds 001 and 002): ᶦ⁻¹Tᵢ = Rz(θᵢ) Tz(dᵢ) Tx(aᵢ) Rx(αᵢ);
//! - modified (Craig; seed 000's table (a_{i−1}, α_{i−1}, d_i, θ_i)): ᶦ⁻¹Tᵢ = Rx(α_{i−1}) Tx(a_{i−1})
//!   Rz(θᵢ) Tz(dᵢ), where a row's `a` and `alpha` hold a_{i−1} and α_{i−1}.
//!
//! A row's `theta` and `d` are constants; the joint variable q + `offset` is added to `theta`
//! (revolute) or to `d` (prismatic). Fixed rows (seed 000's tool row) consume no coordinate.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// What a DH row's variable is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DhJoint {
    /// The variable is added to `theta` (rad).
    Revolute,
    /// The variable is added to `d` (m).
    Prismatic,
    /// A constant transform (no coordinate).
    Fixed,
}

/// Which DH convention a table uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DhConvention {
    /// Rz(θ) Tz(d) Tx(a) Rx(α).
    Standard,
    /// Craig: Rx(α_{i−1}) Tx(a_{i−1}) Rz(θ) Tz(d).
    Modified,
}

/// One DH row (metres, radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhRow {
    /// θ: rotation about z, rad (the constant part for a revolute row).
    pub theta: f64,
    /// d: translation along z, m (the constant part for a prismatic row).
    pub d: f64,
    /// a: translation along x, m (a_{i−1} in the modified convention).
    pub a: f64,
    /// α: rotation about x, rad (α_{i−1} in the modified convention).
    pub alpha: f64,
    /// Which of `theta` and `d` the joint coordinate moves, if any.
    pub joint: DhJoint,
    /// Added to the joint coordinate before it enters `theta` or `d`.
    pub offset: f64,
}

impl DhRow {
    /// A revolute row with zero offset.
    pub fn revolute(theta: f64, d: f64, a: f64, alpha: f64) -> Self {
        Self {
            theta,
            d,
            a,
            alpha,
            joint: DhJoint::Revolute,
            offset: 0.0,
        }
    }
    /// A prismatic row with zero offset.
    pub fn prismatic(theta: f64, d: f64, a: f64, alpha: f64) -> Self {
        Self {
            joint: DhJoint::Prismatic,
            ..Self::revolute(theta, d, a, alpha)
        }
    }
    /// A constant row that consumes no joint coordinate.
    pub fn fixed(theta: f64, d: f64, a: f64, alpha: f64) -> Self {
        Self {
            joint: DhJoint::Fixed,
            ..Self::revolute(theta, d, a, alpha)
        }
    }

    /// The row's transform for joint coordinate `q` (ignored by fixed rows).
    pub fn transform(&self, convention: DhConvention, q: f64) -> Isometry3<f64> {
        let (theta, d) = match self.joint {
            DhJoint::Revolute => (self.theta + q + self.offset, self.d),
            DhJoint::Prismatic => (self.theta, self.d + q + self.offset),
            DhJoint::Fixed => (self.theta, self.d),
        };
        let rz = Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta),
        );
        let tz = Isometry3::translation(0.0, 0.0, d);
        let tx = Isometry3::translation(self.a, 0.0, 0.0);
        let rx = Isometry3::from_parts(
            Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), self.alpha),
        );
        match convention {
            DhConvention::Standard => rz * tz * tx * rx,
            DhConvention::Modified => rx * tx * rz * tz,
        }
    }
}

/// A wrong-sized coordinate vector.
#[derive(Debug, thiserror::Error)]
#[error("DH table '{table}': expected {expected} joint values, got {got}")]
pub struct DhError {
    /// Name of the table.
    pub table: String,
    /// Number of joint coordinates the table takes.
    pub expected: usize,
    /// Number of joint values given.
    pub got: usize,
}

/// A serial chain described by DH rows, with fixed transforms before the first row (world → DH
/// frame 0) and after the last (last DH frame → tool).
#[derive(Debug, Clone)]
pub struct DhTable {
    /// Name of the table (for messages).
    pub name: String,
    /// Standard or modified DH.
    pub convention: DhConvention,
    /// Pose of DH frame 0 in the world frame.
    pub base: Isometry3<f64>,
    /// The DH rows, base to tip.
    pub rows: Vec<DhRow>,
    /// Pose of the tool in the last DH frame.
    pub tool: Isometry3<f64>,
}

impl DhTable {
    /// Number of joint coordinates (rows that are not fixed).
    pub fn dof(&self) -> usize {
        self.rows
            .iter()
            .filter(|r| r.joint != DhJoint::Fixed)
            .count()
    }

    /// World poses of DH frames 0 … N (frame 0 = `base`), without the tool transform.
    pub fn frames(&self, q: &[f64]) -> Result<Vec<Isometry3<f64>>, DhError> {
        if q.len() != self.dof() {
            return Err(DhError {
                table: self.name.clone(),
                expected: self.dof(),
                got: q.len(),
            });
        }
        let mut poses = Vec::with_capacity(self.rows.len() + 1);
        let mut pose = self.base;
        poses.push(pose);
        let mut k = 0;
        for row in &self.rows {
            let qi = if row.joint == DhJoint::Fixed {
                0.0
            } else {
                k += 1;
                q[k - 1]
            };
            pose *= row.transform(self.convention, qi);
            poses.push(pose);
        }
        Ok(poses)
    }

    /// World pose of the tool.
    pub fn tool_pose(&self, q: &[f64]) -> Result<Isometry3<f64>, DhError> {
        let frames = self.frames(q)?;
        let last = frames.last().copied().unwrap_or(self.base);
        Ok(last * self.tool)
    }

    /// World position of the tool.
    pub fn tool_position(&self, q: &[f64]) -> Result<Vector3<f64>, DhError> {
        Ok(self.tool_pose(q)?.translation.vector)
    }
}
