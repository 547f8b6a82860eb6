//! `armlab._armlab`: the compiled half of the Python package (python/armlab wraps it). Every
//! function calls the same library code as the command line, so results and error messages are
//! the CLI's. Runs and sweeps release the GIL.
//!
//! Arrays leave Rust as the bytes of their f64s and become numpy arrays through
//! `numpy.frombuffer` (one copy, no numpy crate: see docs/design.md, "Python").

use armlab::dynamics::derivatives::{
    forward_dynamics_derivatives, rnea_derivatives, DerivativeWorkspace,
};
use armlab::dynamics::{Dynamics, ModelKind};
use armlab::inspect::{build_dynamics, ik_solutions, model_report};
use armlab::kinematics::{forward_kinematics, frame_jacobian_at, frame_pose};
use armlab::multibody::Data;
use armlab::record::{summary_json, write_csv, write_csv_to, Summary, Trace};
use armlab::robot::{ee_is_fallback, load_urdf_with_notes, LoadOptions, Model as RobotModel};
use armlab::run::{RrdOptions, RunBuilder, RunError};
use armlab::scene::{PlantKind, Scene, SceneError};
use armlab::shard::{merge_parts, run_shard, Part, PartInfo, Shard};
use armlab::sweep::{run_sweep, SweepError, SweepOptions, Vary};
use pyo3::exceptions::PyUserWarning;
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyDict};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

mod observe;
mod sim;
mod team;
mod vector;

/// `set=` as the `--set k=v` texts: a dict through armlab._set_args (TOML values), a list of
/// texts as they are, None as none.
pub(crate) fn set_args(py: Python<'_>, set: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<String>> {
    match set {
        None => Ok(Vec::new()),
        Some(s) if s.is_none() => Ok(Vec::new()),
        Some(s) => py
            .import("armlab")?
            .getattr("_set_args")?
            .call1((s,))?
            .extract(),
    }
}

// ---------------------------------------------------------------------------------------------
// Errors: armlab.InputError (bad input, exit code 2 on the CLI) and armlab.ArmlabError (the rest),
// both defined in armlab/_errors.py so that InputError can also be a ValueError.

fn exception(py: Python<'_>, class: &str, message: String) -> PyErr {
    made(
        py.import("armlab._errors")
            .and_then(|m| m.getattr(class))
            .and_then(|c| c.call1((message,))),
    )
}

/// The exception `value` made, or the error of making it.
fn made(value: PyResult<Bound<'_, PyAny>>) -> PyErr {
    match value {
        Ok(value) => PyErr::from_value(value),
        Err(e) => e,
    }
}

pub(crate) fn input_error(py: Python<'_>, message: impl Into<String>) -> PyErr {
    exception(py, "InputError", message.into())
}

/// An InputError carrying the error's structure: `file`, `key`, `expected`, `got` (None where
/// the error has none) beside the CLI's one-line message.
pub(crate) fn structured_input_error(py: Python<'_>, e: &SceneError) -> PyErr {
    let file = (!e.file.as_os_str().is_empty()).then(|| e.file.display().to_string());
    let key = (!e.key.is_empty()).then(|| e.key.clone());
    made(
        py.import("armlab._errors")
            .and_then(|m| m.getattr("InputError"))
            .and_then(|c| {
                c.call1((
                    e.to_string(),
                    file,
                    key,
                    e.expected.as_deref().map(str::to_string),
                    e.got.as_deref().map(str::to_string),
                ))
            }),
    )
}

pub(crate) fn failure(py: Python<'_>, message: impl Into<String>) -> PyErr {
    exception(py, "ArmlabError", message.into())
}

pub(crate) fn run_error(py: Python<'_>, e: RunError) -> PyErr {
    match e {
        RunError::BadInput(e) => structured_input_error(py, &e),
        RunError::Failed(m) => failure(py, m),
    }
}

fn sweep_error(py: Python<'_>, e: SweepError) -> PyErr {
    match e {
        SweepError::BadInput(e) => structured_input_error(py, &e),
        SweepError::Io(m) => failure(py, m),
    }
}

/// Runs `f` with the GIL released; a panic inside becomes an ArmlabError (PyO3 would raise a
/// `PanicException`, a BaseException that `except Exception` does not catch).
pub(crate) fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    py.detach(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)))
        .map_err(|panic| {
            let text = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".to_string());
            failure(py, format!("internal error (a panic): {text}"))
        })
}

/// The CLI's check of an output path (`--csv`, `--rrd`) before any run
/// (`record::check_writable`: a file path whose folder exists and where a file can be made).
pub(crate) fn check_output(py: Python<'_>, flag: &str, path: &Path) -> PyResult<()> {
    armlab::record::check_writable(path)
        .map_err(|why| input_error(py, format!("--{flag} {}: {why}", path.display())))
}

/// Loads a scene as the CLI does (read through the input bound, the built-in laws).
pub(crate) fn load_scene(path: &Path, set: &[String]) -> Result<Scene, RunError> {
    Scene::load_with(path, set, armlab::scene::Registry::builtin()).map_err(RunError::from)
}

// ---------------------------------------------------------------------------------------------
// Arrays.

/// A float64 numpy array of `shape` holding `data` (row-major), writable.
pub(crate) fn array<'py>(
    py: Python<'py>,
    data: &[f64],
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    let bytes: Vec<u8> = data.iter().flat_map(|x| x.to_ne_bytes()).collect();
    let buffer = PyByteArray::new(py, &bytes);
    py.import("numpy")?
        .getattr("frombuffer")?
        .call1((buffer, "float64"))?
        .call_method1("reshape", (shape.to_vec(),))
}

pub(crate) fn matrix<'py>(
    py: Python<'py>,
    m: &nalgebra::DMatrix<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    // nalgebra is column-major; numpy wants rows.
    let rows: Vec<f64> = (0..m.nrows())
        .flat_map(|r| (0..m.ncols()).map(move |c| m[(r, c)]))
        .collect();
    array(py, &rows, &[m.nrows(), m.ncols()])
}

/// A vector of real numbers from Python: any float sequence or array, refusing complex values
/// (numpy would hand over their real part with only a warning) with an InputError.
pub(crate) struct Real(pub(crate) Vec<f64>);

impl std::ops::Deref for Real {
    type Target = Vec<f64>;
    fn deref(&self) -> &Vec<f64> {
        &self.0
    }
}

impl<'py> FromPyObject<'_, 'py> for Real {
    type Error = PyErr;

    fn extract(obj: pyo3::Borrowed<'_, 'py, PyAny>) -> PyResult<Self> {
        let py = obj.py();
        let obj = obj.to_owned();
        let complex = if let Ok(dtype) = obj.getattr("dtype") {
            let kind: String = dtype.getattr("kind")?.extract()?;
            (!matches!(kind.as_str(), "b" | "i" | "u" | "f"))
                .then(|| dtype.str().map(|s| s.to_string()))
        } else if let Ok(items) = obj.try_iter() {
            let mut found = None;
            for item in items {
                let item = item?;
                if item.is_instance_of::<pyo3::types::PyComplex>() {
                    found = Some(item.repr().map(|r| r.to_string()));
                    break;
                }
            }
            found
        } else {
            None
        };
        if let Some(what) = complex {
            return Err(input_error(
                py,
                format!("expected real numbers, got {}", what?),
            ));
        }
        Ok(Real(obj.extract()?))
    }
}

/// An InputError unless every value of a result is finite (inputs so large that the model
/// overflows give NaN or inf: refused rather than returned).
pub(crate) fn finite_result(py: Python<'_>, what: &str, values: &[f64]) -> PyResult<()> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(input_error(
            py,
            format!("{what}: the result is not finite (the inputs are too large for the model)"),
        ))
    }
}

/// The CLI's check of a joint vector (`--q`, `--qd`, `--qdd`): n finite values.
pub(crate) fn check_vector(
    py: Python<'_>,
    flag: &str,
    values: &[f64],
    joints: &[String],
) -> PyResult<()> {
    if values.len() != joints.len() {
        return Err(input_error(
            py,
            format!(
                "--{flag}: expected {} values (one per joint: {}), got {}",
                joints.len(),
                joints.join(", "),
                values.len()
            ),
        ));
    }
    if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(input_error(
            py,
            format!("--{flag}: value {} must be finite, got {v}", i + 1),
        ));
    }
    Ok(())
}

pub(crate) fn json_value<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.getattr("loads")?.call1((text,))
}

pub(crate) fn parse_plant(py: Python<'_>, plant: Option<&str>) -> PyResult<Option<PlantKind>> {
    match plant {
        None => Ok(None),
        Some("rapier") => Ok(Some(PlantKind::Rapier)),
        Some("analytic") => Ok(Some(PlantKind::Analytic)),
        Some(other) => Err(input_error(
            py,
            format!("--plant {other}: expected rapier or analytic"),
        )),
    }
}

// ---------------------------------------------------------------------------------------------
// Model.

/// A robot loaded from URDF with its dynamic model, as `armlab model` builds them.
#[pyclass(frozen, module = "armlab")]
struct Model {
    robot: Arc<RobotModel>,
    dynamics: Mutex<Box<dyn Dynamics>>,
    urdf: PathBuf,
}

impl Model {
    fn with_dynamics<T>(&self, f: impl FnOnce(&mut dyn Dynamics) -> T) -> T {
        // A panic inside a model call poisons the lock; the model itself holds no half-written
        // state between calls (every output buffer is the caller's), so it stays usable.
        let mut guard = self.dynamics.lock().unwrap_or_else(|p| p.into_inner());
        f(guard.as_mut())
    }

    fn joints(&self) -> Vec<String> {
        self.robot.joint_names()
    }

    fn state(&self, py: Python<'_>, flag: &str, v: Option<Vec<f64>>) -> PyResult<Vec<f64>> {
        let v = v.unwrap_or_else(|| vec![0.0; self.robot.dof()]);
        check_vector(py, flag, &v, &self.joints())?;
        Ok(v)
    }
}

#[pymethods]
impl Model {
    #[new]
    #[pyo3(signature = (urdf, ee=None, model="generic", strict=false, balance_inertia=false))]
    fn new(
        py: Python<'_>,
        urdf: PathBuf,
        ee: Option<String>,
        model: &str,
        strict: bool,
        balance_inertia: bool,
    ) -> PyResult<Self> {
        let kind = match model {
            "closed_form" | "closed-form" => ModelKind::ClosedForm,
            "generic" | "urdf" => ModelKind::Generic,
            other => {
                return Err(input_error(
                    py,
                    format!("--model {other}: expected closed_form or generic"),
                ))
            }
        };
        let options = LoadOptions {
            ee,
            strict,
            balance_inertia,
        };
        let loaded =
            load_urdf_with_notes(&urdf, &options).map_err(|e| input_error(py, e.to_string()))?;
        // The CLI prints the loader's notes on stderr; here they are warnings.
        let mut notes: Vec<String> = loaded.notes.iter().map(|n| n.to_string()).collect();
        let robot = Arc::new(loaded.model);
        if ee_is_fallback(&robot, &options) {
            notes.push(format!(
                "{}: no link named 'ee' and no ee=: using the chain's last link '{}' as the tool",
                urdf.display(),
                robot.frames[robot.ee_frame].name
            ));
        }
        let category = py.get_type::<PyUserWarning>();
        for note in notes {
            let text = std::ffi::CString::new(note.replace('\0', " ")).unwrap_or_default();
            PyErr::warn(py, &category, &text, 1)?;
        }
        let dynamics = build_dynamics(&robot, kind).map_err(|e| {
            input_error(
                py,
                format!("{}: --model {}: {e}", urdf.display(), kind.name()),
            )
        })?;
        Ok(Model {
            robot,
            dynamics: Mutex::new(dynamics),
            urdf,
        })
    }

    /// URDF `<robot name>`.
    #[getter]
    fn name(&self) -> String {
        self.robot.name.clone()
    }

    /// Number of movable joints n.
    #[getter]
    fn dof(&self) -> usize {
        self.robot.dof()
    }

    /// Movable joint names, in coordinate order.
    #[getter(joints)]
    fn joint_names(&self) -> Vec<String> {
        self.joints()
    }

    /// The tool link.
    #[getter]
    fn ee_link(&self) -> String {
        self.robot.frames[self.robot.ee_frame].name.clone()
    }

    /// "closed-form" or "generic".
    #[getter]
    fn kind(&self) -> &'static str {
        match self.with_dynamics(|d| d.kind()) {
            ModelKind::ClosedForm => "closed-form",
            ModelKind::Generic => "generic",
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "armlab.Model({:?}, robot={:?}, dof={}, model={:?})",
            self.urdf.display().to_string(),
            self.robot.name,
            self.robot.dof(),
            self.kind()
        )
    }

    /// M(q), n×n.
    fn mass_matrix<'py>(&self, py: Python<'py>, q: Real) -> PyResult<Bound<'py, PyAny>> {
        check_vector(py, "q", &q, &self.joints())?;
        let n = self.robot.dof();
        let mut m = nalgebra::DMatrix::zeros(n, n);
        self.with_dynamics(|d| d.mass_matrix(&q, &mut m));
        finite_result(py, "mass_matrix", m.as_slice())?;
        matrix(py, &m)
    }

    /// C(q, q̇), n×n, with c = C q̇.
    fn coriolis_matrix<'py>(
        &self,
        py: Python<'py>,
        q: Real,
        qd: Real,
    ) -> PyResult<Bound<'py, PyAny>> {
        check_vector(py, "q", &q, &self.joints())?;
        check_vector(py, "qd", &qd, &self.joints())?;
        let n = self.robot.dof();
        let mut c = nalgebra::DMatrix::zeros(n, n);
        self.with_dynamics(|d| d.coriolis_matrix(&q, &qd, &mut c));
        finite_result(py, "coriolis_matrix", c.as_slice())?;
        matrix(py, &c)
    }

    /// c = C(q, q̇) q̇, (n,).
    fn coriolis<'py>(&self, py: Python<'py>, q: Real, qd: Real) -> PyResult<Bound<'py, PyAny>> {
        check_vector(py, "q", &q, &self.joints())?;
        check_vector(py, "qd", &qd, &self.joints())?;
        let mut c = nalgebra::DVector::zeros(self.robot.dof());
        self.with_dynamics(|d| d.coriolis_vector(&q, &qd, &mut c));
        finite_result(py, "coriolis", c.as_slice())?;
        array(py, c.as_slice(), &[c.len()])
    }

    /// g(q), (n,).
    fn gravity<'py>(&self, py: Python<'py>, q: Real) -> PyResult<Bound<'py, PyAny>> {
        check_vector(py, "q", &q, &self.joints())?;
        let mut g = nalgebra::DVector::zeros(self.robot.dof());
        self.with_dynamics(|d| d.gravity(&q, &mut g));
        finite_result(py, "gravity", g.as_slice())?;
        array(py, g.as_slice(), &[g.len()])
    }

    /// τ = M q̈ + C q̇ + g + F_v q̇, (n,).
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: Real,
        qd: Real,
        qdd: Real,
    ) -> PyResult<Bound<'py, PyAny>> {
        check_vector(py, "q", &q, &self.joints())?;
        check_vector(py, "qd", &qd, &self.joints())?;
        check_vector(py, "qdd", &qdd, &self.joints())?;
        let mut tau = nalgebra::DVector::zeros(self.robot.dof());
        self.with_dynamics(|d| d.inverse_dynamics(&q, &qd, &qdd, &mut tau));
        finite_result(py, "rnea", tau.as_slice())?;
        array(py, tau.as_slice(), &[tau.len()])
    }

    /// (∂τ/∂q, ∂τ/∂q̇) of inverse dynamics τ = M q̈ + C q̇ + g + F_v q̇ at (q, q̇, q̈), each n×n
    /// with row i the derivative of τᵢ: the analytic derivatives of the generic dynamics on the
    /// URDF (as `armlab model --derivatives` prints `drnea_dq`, `drnea_dqd`).
    fn rnea_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: Real,
        qd: Real,
        qdd: Real,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        check_vector(py, "q", &q, &self.joints())?;
        check_vector(py, "qd", &qd, &self.joints())?;
        check_vector(py, "qdd", &qdd, &self.joints())?;
        let mut data = Data::new(&self.robot);
        let mut ws = DerivativeWorkspace::new(&self.robot);
        rnea_derivatives(&self.robot, &mut data, &mut ws, &q, &qd, &qdd);
        finite_result(py, "rnea_derivatives", ws.drnea_dq.as_slice())?;
        finite_result(py, "rnea_derivatives", ws.drnea_dqd.as_slice())?;
        Ok((matrix(py, &ws.drnea_dq)?, matrix(py, &ws.drnea_dqd)?))
    }

    /// (∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ) of forward dynamics q̈ = M⁻¹(τ − C q̇ − g − F_v q̇) at (q, q̇, τ),
    /// each n×n with row i the derivative of q̈ᵢ (as `armlab model --derivatives` prints
    /// `dfd_dq`, `dfd_dqd`, `dfd_dtau`).
    #[allow(clippy::type_complexity)]
    fn forward_dynamics_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: Real,
        qd: Real,
        tau: Real,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        check_vector(py, "q", &q, &self.joints())?;
        check_vector(py, "qd", &qd, &self.joints())?;
        check_vector(py, "tau", &tau, &self.joints())?;
        let mut data = Data::new(&self.robot);
        let mut ws = DerivativeWorkspace::new(&self.robot);
        if !forward_dynamics_derivatives(&self.robot, &mut data, &mut ws, &q, &qd, &tau) {
            return Err(input_error(
                py,
                format!(
                    "{}: --derivatives: expected a positive-definite mass matrix at q, got a singular one",
                    self.urdf.display()
                ),
            ));
        }
        for m in [&ws.dfd_dq, &ws.dfd_dqd, &ws.dfd_dtau] {
            finite_result(py, "forward_dynamics_derivatives", m.as_slice())?;
        }
        Ok((
            matrix(py, &ws.dfd_dq)?,
            matrix(py, &ws.dfd_dqd)?,
            matrix(py, &ws.dfd_dtau)?,
        ))
    }

    /// The tool's 6×n geometric Jacobian in the base frame, linear rows first.
    fn jacobian<'py>(&self, py: Python<'py>, q: Real) -> PyResult<Bound<'py, PyAny>> {
        check_vector(py, "q", &q, &self.joints())?;
        let mut data = Data::new(&self.robot);
        forward_kinematics(&self.robot, &mut data, &q);
        let mut jac = nalgebra::DMatrix::zeros(6, self.robot.dof());
        frame_jacobian_at(&self.robot, &data, self.robot.ee_frame, &mut jac);
        finite_result(py, "jacobian", jac.as_slice())?;
        matrix(py, &jac)
    }

    /// The tool's pose in the base frame as a 4×4 homogeneous transform (m).
    fn fk<'py>(&self, py: Python<'py>, q: Real) -> PyResult<Bound<'py, PyAny>> {
        check_vector(py, "q", &q, &self.joints())?;
        let mut data = Data::new(&self.robot);
        forward_kinematics(&self.robot, &mut data, &q);
        let pose = frame_pose(&self.robot, &data, self.robot.ee_frame);
        let h = pose.to_homogeneous();
        finite_result(py, "fk", h.as_slice())?;
        matrix(py, &nalgebra::DMatrix::from_fn(4, 4, |r, c| h[(r, c)]))
    }

    /// Every closed-form IK branch for the tool position x (m, (3,)), or one damped-least-squares
    /// solution for robots without closed forms; `base` is where the robot stands in the world.
    #[pyo3(signature = (x, base=None))]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        x: Real,
        base: Option<Real>,
    ) -> PyResult<Vec<Bound<'py, PyAny>>> {
        let axes = ["x".to_string(), "y".to_string(), "z".to_string()];
        check_vector(py, "x", &x, &axes)?;
        let base = base.map(|b| b.0).unwrap_or_else(|| vec![0.0; 3]);
        check_vector(py, "base", &base, &axes)?;
        let local = nalgebra::Vector3::new(x[0] - base[0], x[1] - base[1], x[2] - base[2]);
        let (solutions, _) = ik_solutions(&self.robot, &local).map_err(|e| {
            let text: Vec<String> = x.iter().map(|v| v.to_string()).collect();
            input_error(
                py,
                format!("{}: --x {}: {e}", self.urdf.display(), text.join(",")),
            )
        })?;
        solutions.iter().map(|q| array(py, q, &[q.len()])).collect()
    }

    /// The `armlab model --json` document at (q, q̇, q̈) as a dict.
    #[pyo3(signature = (q, qd=None, qdd=None))]
    fn report<'py>(
        &self,
        py: Python<'py>,
        q: Real,
        qd: Option<Real>,
        qdd: Option<Real>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let q = self.state(py, "q", Some(q.0))?;
        let qd = self.state(py, "qd", qd.map(|v| v.0))?;
        let qdd = self.state(py, "qdd", qdd.map(|v| v.0))?;
        let doc = self.with_dynamics(|d| model_report(&self.robot, d, &q, &qd, &qdd));
        json_value(py, &doc.to_string())
    }
}

// ---------------------------------------------------------------------------------------------
// Runs.

/// One finished (or stopped) run: its samples as numpy columns and its summary.
#[pyclass(frozen, module = "armlab")]
pub(crate) struct RunResult {
    pub(crate) trace: Trace,
    pub(crate) summary: Summary,
}

impl RunResult {
    fn column<'py>(
        &self,
        py: Python<'py>,
        width: usize,
        pick: impl Fn(&armlab::record::Sample, &mut Vec<f64>),
    ) -> PyResult<Bound<'py, PyAny>> {
        let mut data = Vec::with_capacity(self.trace.samples.len() * width);
        for s in &self.trace.samples {
            pick(s, &mut data);
        }
        array(py, &data, &[self.trace.samples.len(), width])
    }
}

#[pymethods]
impl RunResult {
    /// Sample times, s, (N,).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t: Vec<f64> = self.trace.samples.iter().map(|s| s.t).collect();
        array(py, &t, &[t.len()])
    }

    /// Joint positions, rad or m, (N, n).
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.column(py, self.trace.dof(), |s, out| out.extend(&s.q))
    }

    /// Joint velocities, rad/s or m/s, (N, n).
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.column(py, self.trace.dof(), |s, out| out.extend(&s.qd))
    }

    /// Reference joint positions, (N, n).
    #[getter]
    fn q_ref<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.column(py, self.trace.dof(), |s, out| out.extend(&s.q_ref))
    }

    /// Commanded joint torques or forces, N m or N, held over the step that follows, (N, n).
    #[getter]
    fn tau<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.column(py, self.trace.dof(), |s, out| out.extend(&s.tau))
    }

    /// Tool position in the world, m, (N, 3).
    #[getter]
    fn ee<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.column(py, 3, |s, out| out.extend(s.ee.iter()))
    }

    /// Contact force on the robot, world frame, N, (N, 3).
    #[getter]
    fn force<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.column(py, 3, |s, out| out.extend(s.force.iter()))
    }

    /// The controller's named signals (parameter estimates, filtered force, ...): name → (N,).
    #[getter]
    fn extras<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(py);
        for (i, name) in self.trace.extra_names().into_iter().enumerate() {
            let v: Vec<f64> = self.trace.samples.iter().map(|s| s.extras[i].1).collect();
            dict.set_item(name, array(py, &v, &[v.len()])?)?;
        }
        Ok(dict)
    }

    /// Movable joint names, in column order.
    #[getter]
    fn joints(&self) -> Vec<String> {
        self.trace.joint_names.clone()
    }

    /// The JSON summary of `armlab run --json` as a dict (status, metrics, final state, ...).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_value(py, &summary_json(&self.summary))
    }

    /// The CSV `armlab run --csv` writes; with `path`, written there (whole or not at all)
    /// and None returned.
    #[pyo3(signature = (path=None))]
    fn to_csv(&self, py: Python<'_>, path: Option<PathBuf>) -> PyResult<Option<String>> {
        if let Some(p) = path {
            return write_csv(&self.trace, &p)
                .map(|()| None)
                .map_err(|e| failure(py, e.to_string()));
        }
        let mut out = Vec::new();
        write_csv_to(&self.trace, &mut out, Path::new("<memory>"))
            .map_err(|e| failure(py, e.to_string()))?;
        String::from_utf8(out)
            .map(Some)
            .map_err(|e| failure(py, e.to_string()))
    }

    fn __len__(&self) -> usize {
        self.trace.samples.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "armlab.RunResult(robot={:?}, plant={:?}, samples={}, status={:?})",
            self.summary.robot,
            self.summary.plant,
            self.trace.samples.len(),
            self.summary.status
        )
    }
}

/// How long a run goes with the GIL released before it takes the GIL back to look for Ctrl-C.
const SIGNAL_CHECK: std::time::Duration = std::time::Duration::from_millis(10);

/// Runs a scene file, as `armlab run SCENE --set k=v ..`; the GIL is released while it runs,
/// and taken back every 10 ms to check for signals. Ctrl-C stops the run at its next step as
/// SIGINT stops the CLI's (a recording asked for is closed with every step so far) and then
/// raises KeyboardInterrupt, within 0.1 s.
#[pyfunction]
#[pyo3(signature = (scene, plant=None, set=Vec::new(), rrd=None))]
fn run(
    py: Python<'_>,
    scene: PathBuf,
    plant: Option<&str>,
    set: Vec<String>,
    rrd: Option<PathBuf>,
) -> PyResult<RunResult> {
    let plant = parse_plant(py, plant)?;
    if let Some(p) = &rrd {
        check_output(py, "rrd", p)?;
    }
    let cancel = Arc::new(AtomicBool::new(false));
    let run = detached(py, || -> Result<_, RunError> {
        let scene = load_scene(&scene, &set)?;
        let kind = plant.unwrap_or(scene.plant.kind);
        RunBuilder::new(&scene)
            .plant(kind)
            .cancel(cancel.clone())
            .rrd_options(RrdOptions {
                path: rrd,
                spawn: false,
            })
            .trace(true)
            .build()
    })?;
    let mut run = run.map_err(|e| run_error(py, e))?;
    loop {
        let ended = detached(py, || -> Result<bool, RunError> {
            let start = std::time::Instant::now();
            loop {
                if run.step()? != armlab::run::StepOutcome::Continue {
                    return Ok(true);
                }
                if start.elapsed() >= SIGNAL_CHECK {
                    return Ok(false);
                }
            }
        })?;
        if ended.map_err(|e| run_error(py, e))? {
            break;
        }
        if let Err(interrupt) = py.check_signals() {
            cancel.store(true, Ordering::Relaxed);
            // The next step stops the run; finishing closes the recording.
            let _ = detached(py, || run.finish());
            return Err(interrupt);
        }
    }
    let done = detached(py, || run.finish())?;
    let done = done.map_err(|e| run_error(py, e))?;
    Ok(RunResult {
        trace: done.trace,
        summary: done.summary,
    })
}

// ---------------------------------------------------------------------------------------------
// Sweeps (the Python side turns the CSV into rows).

/// One `vary` entry: the `--vary KEY=V1,V2` text, or (key, [value, ..]) whose values are taken
/// as they are (a value may hold a comma).
#[derive(FromPyObject)]
enum VarySpec {
    Text(String),
    Values(String, Vec<String>),
}

fn parse_varies(py: Python<'_>, vary: &[VarySpec]) -> PyResult<Vec<Vary>> {
    vary.iter()
        .map(|v| match v {
            VarySpec::Text(t) => Vary::parse(t).map_err(|e| sweep_error(py, e)),
            VarySpec::Values(key, values) => {
                let shown = format!("{key}={}", values.join(","));
                let k = key.trim();
                if k.is_empty() || k.split('.').any(|s| s.trim().is_empty()) {
                    return Err(input_error(
                        py,
                        format!("--vary {shown}: the key path is empty or has an empty segment"),
                    ));
                }
                if values.is_empty() {
                    return Err(input_error(py, format!("--vary {shown}: no values")));
                }
                if let Some(i) = values.iter().position(|v| v.trim().is_empty()) {
                    return Err(input_error(
                        py,
                        format!("--vary {shown}: value {} is empty", i + 1),
                    ));
                }
                Ok(Vary {
                    key: k.to_string(),
                    values: values.clone(),
                })
            }
        })
        .collect()
}

/// Runs a sweep (or one shard K/N of it) as `armlab sweep` does; returns its CSV text and, for
/// a shard, its sidecar JSON.
#[pyfunction]
#[pyo3(signature = (scene, vary, jobs=1, plant=None, set=Vec::new(), shard=None))]
fn sweep_csv(
    py: Python<'_>,
    scene: PathBuf,
    vary: Vec<VarySpec>,
    jobs: i64,
    plant: Option<&str>,
    set: Vec<String>,
    shard: Option<(usize, usize)>,
) -> PyResult<(String, Option<String>)> {
    let varies = parse_varies(py, &vary)?;
    if jobs < 0 {
        return Err(input_error(
            py,
            format!("--jobs: expected at least 1, got {jobs}"),
        ));
    }
    let jobs = jobs as usize;
    let shard = shard
        .map(|(k, n)| Shard::parse(&format!("{k}/{n}")))
        .transpose()
        .map_err(|e| sweep_error(py, e))?;
    let cancel = Arc::new(AtomicBool::new(false));
    let options = SweepOptions {
        jobs,
        plant: parse_plant(py, plant)?,
        overrides: set,
        progress: false,
        cancel: Some(cancel.clone()),
        ..SweepOptions::default()
    };
    // The sweep goes on a thread of its own; this one waits with the GIL released and takes it
    // back every 10 ms to check for signals. On Ctrl-C the cancel flag stops every running
    // combination at its next step (and starts no other), and KeyboardInterrupt is raised once
    // the sweep's thread has ended: nothing is kept, as the CLI's ended process keeps nothing.
    let (sent, received) = std::sync::mpsc::channel();
    let worker = std::thread::spawn(move || {
        let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(
            || -> Result<(Vec<u8>, Option<String>), SweepError> {
                let text = |b: Result<Vec<u8>, String>| b.map_err(SweepError::Io);
                match shard {
                    Some(shard) => {
                        let part = run_shard(&scene, &varies, &options, shard)?;
                        Ok((text(part.csv_bytes())?, Some(part.sidecar_json())))
                    }
                    None => Ok((
                        text(run_sweep(&scene, &varies, &options)?.csv_bytes())?,
                        None,
                    )),
                }
            },
        ));
        // The receiver is gone only if the caller was interrupted: nothing to hand over then.
        let _ = sent.send(out);
    });
    let mut receiver = received;
    let out = loop {
        let (r, got) = py.detach(move || {
            let got = receiver.recv_timeout(SIGNAL_CHECK);
            (receiver, got)
        });
        receiver = r;
        match got {
            Ok(out) => break out,
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                if let Err(interrupt) = py.check_signals() {
                    cancel.store(true, Ordering::Relaxed);
                    py.detach(|| {
                        let _ = worker.join();
                    });
                    return Err(interrupt);
                }
            }
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                return Err(failure(py, "the sweep's thread ended without a result"))
            }
        }
    };
    py.detach(|| {
        let _ = worker.join();
    });
    let out = out.map_err(|_| failure(py, "internal error (a panic) in the sweep"))?;
    let (csv, sidecar) = out.map_err(|e| sweep_error(py, e))?;
    let csv = String::from_utf8(csv).map_err(|e| failure(py, e.to_string()))?;
    Ok((csv, sidecar))
}

/// How many combinations the `--vary` specifications give.
#[pyfunction]
fn combinations(py: Python<'_>, vary: Vec<VarySpec>) -> PyResult<usize> {
    Ok(parse_varies(py, &vary)?
        .iter()
        .map(|v| v.values.len())
        .product())
}

/// Joins shard parts, each (name, CSV text, sidecar JSON), into the unsharded CSV text.
#[pyfunction]
fn merge_csv(py: Python<'_>, parts: Vec<(String, String, String)>) -> PyResult<String> {
    let parts = parts
        .into_iter()
        .map(|(name, csv, sidecar)| {
            let info: PartInfo = serde_json::from_str(&sidecar)
                .map_err(|e| input_error(py, format!("{name}: not a shard sidecar: {e}")))?;
            Ok(Part {
                name,
                csv: csv.into_bytes(),
                info,
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    let bytes = merge_parts(&parts).map_err(|e| sweep_error(py, e))?;
    String::from_utf8(bytes).map_err(|e| failure(py, e.to_string()))
}

// ---------------------------------------------------------------------------------------------
// The linearised closed loop.

/// Linearises a scene file's closed loop as `armlab linearize SCENE [--t T] --set k=v .. --json`
/// does, with the GIL released; returns that JSON text.
#[pyfunction]
#[pyo3(signature = (scene, t=None, set=Vec::new()))]
fn linearize_json(
    py: Python<'_>,
    scene: PathBuf,
    t: Option<f64>,
    set: Vec<String>,
) -> PyResult<String> {
    use armlab::linearize::{linearize, LinearizeError, LinearizeOptions, OperatingPoint};
    // Boxed: the error is large beside the JSON text.
    let out = detached(py, || -> Result<String, Box<LinearizeError>> {
        let scene = load_scene(&scene, &set).map_err(|e| match e {
            RunError::BadInput(e) => LinearizeError::BadInput(e),
            RunError::Failed(m) => LinearizeError::Failed(m),
        })?;
        let options = LinearizeOptions {
            at: t.map_or(OperatingPoint::Equilibrium, OperatingPoint::Time),
            plant: None,
        };
        let l = linearize(&scene, &options)?;
        Ok(l.to_json().to_string())
    })?;
    out.map_err(|e| match *e {
        LinearizeError::BadInput(e)
        | LinearizeError::NoEquilibrium(e)
        | LinearizeError::NotLinearizable(e) => structured_input_error(py, &e),
        LinearizeError::Failed(m) => failure(py, m),
    })
}

#[pymodule]
fn _armlab(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Model>()?;
    m.add_class::<RunResult>()?;
    m.add_class::<sim::Simulation>()?;
    m.add_class::<sim::SimModel>()?;
    m.add_class::<sim::BuiltinLaw>()?;
    m.add_class::<observe::Observation>()?;
    m.add_class::<observe::VectorObservation>()?;
    m.add_class::<observe::Reference>()?;
    m.add_class::<vector::VectorSimulation>()?;
    m.add_function(wrap_pyfunction!(sim::_bench_rust_steps, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_csv, m)?)?;
    m.add_function(wrap_pyfunction!(combinations, m)?)?;
    m.add_function(wrap_pyfunction!(merge_csv, m)?)?;
    m.add_function(wrap_pyfunction!(linearize_json, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
