//! The analytic derivatives of inverse and forward dynamics against central differences on every
//! shipped robot and a branched tree, and their exact identities.
//!
//! Plain central differences with step h = 1e-6 have a truncation error h²/6 |f'''| (about 1e-13
//! here) and a rounding error about ε |f| / h (ε = 2.2e-16, so 2e-10 |f|), which forward dynamics
//! multiplies by the conditioning of M: on the UR5's light wrist that reaches 3e-6 of ∂q̈/∂q̇.
//! The forward-dynamics references are therefore central differences at h = 1e-4 and h/2 combined
//! by Richardson extrapolation (truncation O(h⁴), about 1e-14; rounding about 4e-12 |f| κ(M)); the
//! inverse-dynamics ones are the plain h = 1e-6 differences, M not entering there. Both are
//! checked to 1e-6 of the matrix's largest entry (with a floor of 1).

mod common;

use armlab::dynamics::derivatives::{
    forward_dynamics_derivatives, rnea_derivatives, DerivativeWorkspace,
};
use armlab::dynamics::{forward_dynamics, rnea, Data};
use armlab::multibody::Model;
use armlab::robot::{parse_urdf, LoadOptions};
use common::{random_q, shipped_robots, Rng};
use nalgebra::{DMatrix, DVector};

const H: f64 = 1e-6;
const TOL: f64 = 1e-6;

/// Inverse dynamics with viscous friction, as `Dynamics::inverse_dynamics` of the generic model.
fn id(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], qdd: &[f64]) -> DVector<f64> {
    rnea(model, data, q, qd, qdd);
    DVector::from_fn(model.dof(), |i, _| {
        data.tau[i] + model.joints[i].damping * qd[i]
    })
}

fn fd(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], tau: &[f64]) -> DVector<f64> {
    let mut out = DVector::zeros(model.dof());
    assert!(forward_dynamics(model, data, q, qd, tau, &mut out));
    out
}

/// Central differences of `f` along each coordinate of `x` with step `h`: column j is ∂f/∂x_j.
fn central_step(x: &[f64], h: f64, mut f: impl FnMut(&[f64]) -> DVector<f64>) -> DMatrix<f64> {
    let n = x.len();
    let mut out = DMatrix::zeros(f(x).len(), n);
    let mut xp = x.to_vec();
    for j in 0..n {
        xp[j] = x[j] + h;
        let fp = f(&xp);
        xp[j] = x[j] - h;
        let fm = f(&xp);
        xp[j] = x[j];
        out.set_column(j, &((fp - fm) / (2.0 * h)));
    }
    out
}

/// Plain central differences with step [`H`].
fn central(x: &[f64], f: impl FnMut(&[f64]) -> DVector<f64>) -> DMatrix<f64> {
    central_step(x, H, f)
}

/// Central differences at steps 1e-4 and 5e-5, Richardson-extrapolated: (4 D(h/2) − D(h)) / 3.
fn richardson(x: &[f64], mut f: impl FnMut(&[f64]) -> DVector<f64>) -> DMatrix<f64> {
    let coarse = central_step(x, 1e-4, &mut f);
    let fine = central_step(x, 5e-5, &mut f);
    (fine * 4.0 - coarse) / 3.0
}

/// max |a − b| over max(1, max |b|): the error relative to the reference's size.
fn rel_err(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).amax() / b.amax().max(1.0)
}

/// A branched tree with revolute and prismatic joints, rotated joint frames and damping.
fn tree() -> Model {
    let link = |name: &str, m: f64| {
        format!(
            r#"<link name="{name}"><inertial><origin xyz="0.05 0.02 0.1" rpy="0.1 0.2 0.3"/>
            <mass value="{m}"/><inertia ixx="0.02" ixy="0.001" ixz="0.002" iyy="0.03" iyz="0.003" izz="0.04"/>
            </inertial></link>"#
        )
    };
    let joint = |name: &str,
                 kind: &str,
                 parent: &str,
                 child: &str,
                 xyz: &str,
                 rpy: &str,
                 axis: &str| {
        format!(
            r#"<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>
            <origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>
            <limit lower="-1" upper="1" effort="100" velocity="10"/><dynamics damping="0.2"/></joint>"#
        )
    };
    let text = format!(
        r#"<robot name="tree"><link name="base"/>{}{}{}{}{}{}{}{}{}{}</robot>"#,
        link("a", 2.0),
        link("b", 1.5),
        link("c", 1.0),
        link("d", 0.7),
        link("e", 0.5),
        joint("j1", "revolute", "base", "a", "0 0 0.1", "0 0 0", "0 0 1"),
        joint("j2", "revolute", "a", "b", "0.1 0 0.3", "0.3 0 0", "0 1 0"),
        joint("j3", "prismatic", "a", "c", "0 0.2 0.1", "0 0.4 0", "1 0 0"),
        joint(
            "j4",
            "revolute",
            "b",
            "d",
            "0 0 0.4",
            "0.1 0.2 0.3",
            "0.6 0 0.8"
        ),
        joint("j5", "prismatic", "d", "e", "0.1 0 0", "0 0 0", "0 0 1"),
    );
    parse_urdf(
        &text,
        std::path::Path::new("tree.urdf"),
        &LoadOptions::default(),
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

fn models() -> Vec<Model> {
    let mut all: Vec<Model> = shipped_robots().iter().map(|m| (**m).clone()).collect();
    all.push(tree());
    all
}

#[test]
fn the_derivatives_match_central_differences_on_every_robot() {
    let mut rng = Rng::new(23);
    for model in models() {
        let n = model.dof();
        let mut data = Data::new(&model);
        let mut probe = Data::new(&model);
        let mut ws = DerivativeWorkspace::new(&model);
        let mut worst = [0.0f64; 5];
        for _ in 0..20 {
            let q = random_q(&model, &mut rng);
            let qd = rng.vec(n, -2.0, 2.0);
            let qdd = rng.vec(n, -3.0, 3.0);
            let tau = rng.vec(n, -5.0, 5.0);
            rnea_derivatives(&model, &mut data, &mut ws, &q, &qd, &qdd);
            let dq = central(&q, |x| id(&model, &mut probe, x, &qd, &qdd));
            let dqd = central(&qd, |x| id(&model, &mut probe, &q, x, &qdd));
            worst[0] = worst[0].max(rel_err(&ws.drnea_dq, &dq));
            worst[1] = worst[1].max(rel_err(&ws.drnea_dqd, &dqd));

            assert!(forward_dynamics_derivatives(
                &model, &mut data, &mut ws, &q, &qd, &tau
            ));
            let fq = richardson(&q, |x| fd(&model, &mut probe, x, &qd, &tau));
            let fqd = richardson(&qd, |x| fd(&model, &mut probe, &q, x, &tau));
            let ftau = richardson(&tau, |x| fd(&model, &mut probe, &q, &qd, x));
            worst[2] = worst[2].max(rel_err(&ws.dfd_dq, &fq));
            worst[3] = worst[3].max(rel_err(&ws.dfd_dqd, &fqd));
            worst[4] = worst[4].max(rel_err(&ws.dfd_dtau, &ftau));
        }
        eprintln!(
            "{}: worst relative errors {:?}",
            model.name,
            worst.map(|w| format!("{w:.1e}"))
        );
        for (k, w) in worst.iter().enumerate() {
            assert!(*w < TOL, "{} matrix {k}: {w:e}", model.name);
        }
    }
}

#[test]
fn at_rest_the_velocity_derivative_is_the_damping_and_the_position_one_a_symmetric_hessian() {
    let mut rng = Rng::new(5);
    for model in models() {
        let n = model.dof();
        let mut data = Data::new(&model);
        let mut ws = DerivativeWorkspace::new(&model);
        let zero = vec![0.0; n];
        for _ in 0..10 {
            let q = random_q(&model, &mut rng);
            rnea_derivatives(&model, &mut data, &mut ws, &q, &zero, &zero);
            // ∂τ/∂q̇ at q̇ = 0 is diag(F_v): the velocity terms are quadratic in q̇.
            let damping = DMatrix::from_diagonal(&DVector::from_vec(model.damping()));
            assert!(
                (&ws.drnea_dqd - &damping).amax() < 1e-12,
                "{}: {}",
                model.name,
                ws.drnea_dqd
            );
            // ∂g/∂q is the Hessian of the potential energy, so symmetric.
            let asym = (&ws.drnea_dq - ws.drnea_dq.transpose()).amax();
            assert!(
                asym < 1e-10 * ws.drnea_dq.amax().max(1.0),
                "{}: {asym:e}",
                model.name
            );
        }
    }
}

#[test]
fn the_torque_derivative_of_forward_dynamics_inverts_the_mass_matrix() {
    let mut rng = Rng::new(11);
    for model in models() {
        let n = model.dof();
        let mut data = Data::new(&model);
        let mut ws = DerivativeWorkspace::new(&model);
        for _ in 0..10 {
            let q = random_q(&model, &mut rng);
            let qd = rng.vec(n, -2.0, 2.0);
            let tau = rng.vec(n, -5.0, 5.0);
            assert!(forward_dynamics_derivatives(
                &model, &mut data, &mut ws, &q, &qd, &tau
            ));
            let product = &ws.dfd_dtau * &data.mass_matrix;
            let err = (product - DMatrix::identity(n, n)).amax();
            assert!(err < 1e-10, "{}: {err:e}", model.name);
            // The chain rule's pieces agree: ∂q̈/∂q = −M⁻¹ ∂τ/∂q at the forward-dynamics q̈.
            let back = -(&data.mass_matrix * &ws.dfd_dq);
            assert!(rel_err(&back, &ws.drnea_dq) < 1e-10, "{}", model.name);
        }
    }
}
