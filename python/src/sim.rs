//! `armlab.Simulation`: a scene stepped by the caller with its own torques, over the library's
//! run builder in external mode (`RunBuilder::external`, `Run::step_with`): the CSV, summary and
//! recording are the CLI's. The scene's internal model at the current state is `sim.model`; the
//! scene's own law is `sim.builtin()`.

use crate::observe::{Layout, Observation, Store, Views};
use crate::{failure, input_error, matrix, parse_plant, run_error, set_args, RunResult};
use armlab::assemble::{
    build_controller, build_controller_reference, ee_world, maps_reference_to_joints, prepare,
    Prepared,
};
use armlab::control::{ControlInput, Controller, ModelState};
use armlab::multibody::Data;
use armlab::plant::Sensors;
use armlab::record::{summary_json, Summary, Trace};
use armlab::run::{Run, RunBuilder, RunError, StepOutcome};
use armlab::scene::ObjectConfig;
use armlab::scene::{PlantKind, Scene, Space};
use nalgebra::{Unit, Vector3};
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyBytes;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, MutexGuard};

// ---------------------------------------------------------------------------------------------
// Torques in: a float64 numpy array of the right shape is read through `tobytes()` (one call,
// no per-element objects); anything else goes through `numpy.asarray` and is refused unless its
// dtype is real (bool, integer, float): a complex torque is an error, not its real part.

static NDARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
static FLOAT64: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Reads `obj` as a real array of `shape` into `out` (row-major, length = product of shape).
pub fn read_array(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    shape: &[usize],
    what: &str,
    out: &mut [f64],
) -> PyResult<()> {
    let ndarray = NDARRAY.get_or_try_init(py, || -> PyResult<_> {
        Ok(py.import("numpy")?.getattr("ndarray")?.unbind())
    })?;
    let float64 = FLOAT64.get_or_try_init(py, || -> PyResult<_> {
        Ok(py
            .import("numpy")?
            .getattr("dtype")?
            .call1(("float64",))?
            .unbind())
    })?;
    let mut array = obj.clone();
    let fast = obj.get_type().is(ndarray.bind(py))
        && obj.getattr(intern!(py, "dtype"))?.is(float64.bind(py));
    if !fast {
        let numpy = py.import("numpy")?;
        array = numpy
            .getattr("asarray")?
            .call1((obj,))
            .map_err(|e| input_error(py, format!("{what}: not an array of numbers: {e}")))?;
        let dtype = array.getattr(intern!(py, "dtype"))?;
        let kind: String = dtype.getattr("kind")?.extract()?;
        if !matches!(kind.as_str(), "b" | "i" | "u" | "f") {
            return Err(input_error(
                py,
                format!(
                    "{what}: expected real numbers, got an array of {}",
                    dtype.str()?
                ),
            ));
        }
        array = array.call_method1("astype", (float64.bind(py),))?;
    }
    let got: Vec<usize> = array.getattr(intern!(py, "shape"))?.extract()?;
    if got != shape {
        return Err(input_error(
            py,
            format!(
                "{what}: expected shape {}, got {}",
                shape_text(shape),
                shape_text(&got)
            ),
        ));
    }
    let bytes = array.call_method0(intern!(py, "tobytes"))?;
    let bytes = bytes.cast::<PyBytes>()?.as_bytes();
    for (v, b) in out.iter_mut().zip(bytes.chunks_exact(8)) {
        *v = f64::from_ne_bytes(b.try_into().expect("8 bytes"));
    }
    Ok(())
}

/// The first non-finite value of `values`, as an InputError naming it.
pub fn check_finite(py: Python<'_>, what: &str, values: &[f64]) -> PyResult<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(input_error(
            py,
            format!("{what}: value {} must be finite, got {}", i, values[i]),
        )),
        None => Ok(()),
    }
}

/// Locks `m` without blocking the interpreter: while another thread holds the lock (it may be
/// running a step with the GIL released and need the GIL back to finish), this one waits with
/// the GIL released too. A poisoned lock (a panic in a step) is taken as it is.
pub fn lock<'a, T>(py: Python<'_>, m: &'a Mutex<T>) -> MutexGuard<'a, T> {
    loop {
        match m.try_lock() {
            Ok(g) => return g,
            Err(std::sync::TryLockError::Poisoned(p)) => return p.into_inner(),
            Err(std::sync::TryLockError::WouldBlock) => {
                py.detach(|| std::thread::sleep(std::time::Duration::from_micros(50)))
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// What a simulation is built from, kept to build its run again at `reset`.

pub struct Setup {
    pub scene: Scene,
    pub prepared: Prepared,
    pub kind: PlantKind,
    pub csv: Option<PathBuf>,
    pub rrd: Option<PathBuf>,
    pub signals: Vec<String>,
    pub trace: bool,
}

impl Setup {
    /// The scene at `scene` with `set`, its robot loaded, on `plant` (default the scene's),
    /// writing nothing: the caller sets the outputs it wants.
    pub fn load(
        py: Python<'_>,
        scene: PathBuf,
        plant: Option<&str>,
        set: Vec<String>,
    ) -> PyResult<Setup> {
        let plant = parse_plant(py, plant)?;
        let loaded = py.detach(|| -> Result<_, RunError> {
            let scene = crate::load_scene(&scene, &set)?;
            let prepared = prepare(&scene)?;
            Ok((scene, prepared))
        });
        let (scene, prepared) = loaded.map_err(|e| run_error(py, e))?;
        let kind = plant.unwrap_or(scene.plant.kind);
        Ok(Setup {
            scene,
            prepared,
            kind,
            csv: None,
            rrd: None,
            signals: Vec::new(),
            trace: false,
        })
    }

    /// A run of the scene (with `q0`, `qd0` in place of the scene's when given).
    pub fn build(
        &self,
        q0: Option<Vec<f64>>,
        qd0: Option<Vec<f64>>,
    ) -> Result<Run<'static>, RunError> {
        let mut scene;
        let scene_ref = if q0.is_some() || qd0.is_some() {
            scene = self.scene.clone();
            if let Some(q0) = q0 {
                scene.robot.q0 = q0;
            }
            if let Some(qd0) = qd0 {
                scene.robot.qd0 = qd0;
            }
            &scene
        } else {
            &self.scene
        };
        let mut b = RunBuilder::new(scene_ref)
            .prepared(Prepared {
                model: self.prepared.model.clone(),
                base: self.prepared.base,
            })
            .plant(self.kind)
            .external()
            .signal_names(self.signals.clone())
            .trace(self.trace);
        if let Some(p) = &self.csv {
            b = b.csv(p.clone());
        }
        if let Some(p) = &self.rrd {
            b = b.rrd(p.clone());
        }
        b.build()
    }

    pub fn joints(&self) -> Vec<String> {
        self.prepared.model.joint_names()
    }

    pub fn space(&self) -> &'static str {
        match self.scene.reference.space {
            Space::Joint => "joint",
            Space::Cartesian => "cartesian",
        }
    }
}

/// Where a run is: "running", "completed" or "stopped" (with the reason).
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    Running,
    Completed,
    Stopped(String),
}

impl Status {
    pub fn after(outcome: &StepOutcome, done: bool) -> Status {
        match outcome {
            StepOutcome::Stopped { reason, .. } => Status::Stopped(reason.clone()),
            _ if done => Status::Completed,
            _ => Status::Running,
        }
    }
    pub fn name(&self) -> &'static str {
        match self {
            Status::Running => "running",
            Status::Completed => "completed",
            Status::Stopped(_) => "stopped",
        }
    }
    pub fn reason(&self) -> Option<String> {
        match self {
            Status::Stopped(r) => Some(r.clone()),
            _ => None,
        }
    }
}

/// A closed run: its summary (JSON text) and, when kept, its trace.
pub struct Closed {
    pub json: String,
    pub summary: Summary,
    pub trace: Option<Trace>,
}

struct State {
    run: Option<Run<'static>>,
    /// The run has not been stepped since it was built (reset may keep it).
    fresh: bool,
    /// reset() was called for this run.
    started: bool,
    store: Option<Store>,
    /// The true state's store, when the scene models sensors.
    true_store: Option<Store>,
    scratch: Vec<f64>,
    tau: Vec<f64>,
    signals: Vec<f64>,
    status: Status,
    closed: Option<Closed>,
    data: Data,
}

/// A scene stepped by the caller: `reset()`, then `step(tau)` until `obs.done`, then
/// `close()` (which writes the CSV and recording asked for and returns the summary). A
/// simulation dropped unclosed writes no CSV (its temporary file is removed): close it, or use
/// it as a context manager.
#[pyclass(frozen, module = "armlab")]
pub struct Simulation {
    setup: Setup,
    state: Mutex<State>,
    dof: usize,
}

impl Simulation {
    fn state(&self, py: Python<'_>) -> MutexGuard<'_, State> {
        // A panic in a step poisons the lock; the state is still what the last step left.
        lock(py, &self.state)
    }

    /// The run, or an InputError saying why there is none.
    fn running<'s>(py: Python<'_>, st: &'s mut State) -> PyResult<&'s mut Run<'static>> {
        if st.closed.is_some() || st.run.is_none() {
            return Err(input_error(
                py,
                "the simulation is closed: reset() starts it again",
            ));
        }
        if !st.started {
            return Err(input_error(
                py,
                "reset() the simulation before the first step",
            ));
        }
        Ok(st.run.as_mut().expect("checked above"))
    }

    fn observe(&self, py: Python<'_>, st: &mut State) -> PyResult<Observation> {
        let State {
            run,
            store,
            true_store,
            scratch,
            ..
        } = st;
        let run = run.as_mut().ok_or_else(|| failure(py, "no run"))?;
        let done = run.is_done();
        let views = self.put(py, run.observation(), store, scratch)?;
        let true_views = if run.has_sensor_models() {
            Some(self.put(py, run.true_observation(), true_store, scratch)?)
        } else {
            None
        };
        let t = run.observation().t;
        Ok(Observation::new(t, done, views, true_views))
    }

    /// `o` into `store` (made, or remade for another layout, here), through `scratch`.
    fn put(
        &self,
        py: Python<'_>,
        o: &armlab::run::Observation,
        store: &mut Option<Store>,
        scratch: &mut Vec<f64>,
    ) -> PyResult<Arc<Views>> {
        let layout = Layout::of(o);
        if store.as_ref().map(|s| s.layout()) != Some(layout) {
            *store = Some(Store::new(py, layout, 1, false, self.setup.space())?);
        }
        scratch.resize(layout.width(), 0.0);
        let store = store.as_ref().expect("made above");
        layout.write(o, scratch);
        store.put(py, 0, scratch);
        Ok(store.views.clone())
    }

    fn check_state(&self, py: Python<'_>, flag: &str, v: &Option<Vec<f64>>) -> PyResult<()> {
        if let Some(v) = v {
            crate::check_vector(py, flag, v, &self.setup.joints())?;
        }
        Ok(())
    }

    /// Closes the run: its summary and trace.
    fn close_run(&self, py: Python<'_>, st: &mut State) -> PyResult<()> {
        if st.closed.is_some() {
            return Ok(());
        }
        let run = st
            .run
            .take()
            .ok_or_else(|| failure(py, "the simulation has no run"))?;
        let keep = self.setup.trace;
        let done = crate::detached(py, || run.finish())?.map_err(|e| run_error(py, e))?;
        st.closed = Some(Closed {
            json: summary_json(&done.summary),
            summary: done.summary,
            trace: keep.then_some(done.trace),
        });
        Ok(())
    }
}

#[pymethods]
impl Simulation {
    #[new]
    #[pyo3(signature = (scene, plant=None, set=None, csv=None, rrd=None, signals=Vec::new(), _trace=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scene: PathBuf,
        plant: Option<&str>,
        set: Option<&Bound<'_, PyAny>>,
        csv: Option<PathBuf>,
        rrd: Option<PathBuf>,
        signals: Vec<String>,
        _trace: bool,
    ) -> PyResult<Self> {
        for (flag, path) in [("csv", &csv), ("rrd", &rrd)] {
            if let Some(p) = path {
                crate::check_output(py, flag, p)?;
            }
        }
        if let (Some(a), Some(b)) = (&csv, &rrd) {
            if a == b {
                return Err(input_error(
                    py,
                    format!(
                        "--csv and --rrd: expected two different files, both are {}",
                        a.display()
                    ),
                ));
            }
        }
        let mut setup = Setup::load(py, scene, plant, set_args(py, set)?)?;
        setup.csv = csv;
        setup.rrd = rrd;
        setup.signals = signals;
        setup.trace = _trace;
        let dof = setup.prepared.model.dof();
        let data = Data::new(&setup.prepared.model);
        let run = py
            .detach(|| setup.build(None, None))
            .map_err(|e| run_error(py, e))?;
        let n_signals = setup.signals.len();
        Ok(Simulation {
            setup,
            dof,
            state: Mutex::new(State {
                run: Some(run),
                fresh: true,
                started: false,
                store: None,
                true_store: None,
                scratch: Vec::new(),
                tau: vec![0.0; dof],
                signals: vec![0.0; n_signals],
                status: Status::Running,
                closed: None,
                data,
            }),
        })
    }

    /// Starts the run again at t = 0 (from the scene's q0, qd0 or the ones given) and returns
    /// the first observation. The arrays of earlier observations are left as they were; a
    /// CSV or recording asked for restarts with the new run.
    #[pyo3(signature = (q0=None, qd0=None))]
    fn reset(
        &self,
        py: Python<'_>,
        q0: Option<Vec<f64>>,
        qd0: Option<Vec<f64>>,
    ) -> PyResult<Observation> {
        self.check_state(py, "q0", &q0)?;
        self.check_state(py, "qd0", &qd0)?;
        let mut st = self.state(py);
        let keep = st.fresh && st.run.is_some() && q0.is_none() && qd0.is_none();
        if !keep {
            // The old run goes first, so that its files are closed before the new run opens them.
            st.run = None;
            let run = py
                .detach(|| self.setup.build(q0, qd0))
                .map_err(|e| run_error(py, e))?;
            st.run = Some(run);
        }
        st.fresh = true;
        st.started = true;
        st.closed = None;
        st.store = None; // fresh arrays: the previous episode's observations keep theirs
        let done = st.run.as_ref().is_some_and(|r| r.is_done());
        st.status = if done {
            Status::Completed
        } else {
            Status::Running
        };
        self.observe(py, &mut st)
    }

    /// Applies `tau` ((n,), N m or N) for one control period and returns the next observation.
    /// After the run's end, with a wrong shape or a non-finite value: InputError, nothing
    /// recorded. `signals`: the values of the `signals=` columns, in that order.
    #[pyo3(signature = (tau, signals=None))]
    fn step(
        &self,
        py: Python<'_>,
        tau: &Bound<'_, PyAny>,
        signals: Option<Vec<f64>>,
    ) -> PyResult<Observation> {
        let mut guard = self.state(py);
        let st = &mut *guard;
        Self::running(py, st)?;
        if st.run.as_ref().is_some_and(|r| r.is_done()) {
            return Err(input_error(
                py,
                "step after the run ended (obs.done): reset() starts it again",
            ));
        }
        read_array(py, tau, &[self.dof], "tau", &mut st.tau)?;
        match signals {
            Some(v) if v.len() == st.signals.len() => st.signals.copy_from_slice(&v),
            Some(v) => {
                return Err(input_error(
                    py,
                    format!(
                        "signals: expected {} values ({}), got {}",
                        st.signals.len(),
                        self.setup.signals.join(", "),
                        v.len()
                    ),
                ))
            }
            None if st.signals.is_empty() => {}
            None => {
                return Err(input_error(
                    py,
                    format!(
                        "signals: expected values for {}",
                        self.setup.signals.join(", ")
                    ),
                ))
            }
        }
        let State {
            run, tau, signals, ..
        } = st;
        let run = run.as_mut().expect("checked by running()");
        let outcome = run.step_with(tau, signals).map_err(|e| run_error(py, e))?;
        st.fresh = false;
        st.status = Status::after(&outcome, run.is_done());
        self.observe(py, st)
    }

    /// The current observation (what the last `reset` or `step` returned).
    fn observation(&self, py: Python<'_>) -> PyResult<Observation> {
        let mut st = self.state(py);
        Self::running(py, &mut st)?;
        self.observe(py, &mut st)
    }

    /// Ends the run (the remaining steps are not run: a run closed early is "stopped"), writes
    /// the CSV and recording asked for and returns the summary dict of `armlab run --json`.
    /// Closing again returns the same summary.
    fn close<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut st = self.state(py);
        self.close_run(py, &mut st)?;
        crate::json_value(py, &st.closed.as_ref().expect("closed above").json)
    }

    /// The closed run as a RunResult (for `armlab.run(controller=fn)`: needs `_trace=True`).
    fn _result(&self, py: Python<'_>) -> PyResult<RunResult> {
        let mut st = self.state(py);
        self.close_run(py, &mut st)?;
        let closed = st.closed.as_mut().expect("closed above");
        let trace = closed
            .trace
            .take()
            .ok_or_else(|| failure(py, "the run kept no trace"))?;
        Ok(RunResult {
            trace,
            summary: closed.summary.clone(),
        })
    }

    fn __enter__(slf: Py<Self>) -> Py<Self> {
        slf
    }

    #[pyo3(signature = (*_args))]
    fn __exit__(&self, py: Python<'_>, _args: &Bound<'_, pyo3::types::PyTuple>) -> PyResult<bool> {
        let mut st = self.state(py);
        if st.closed.is_none() && st.run.is_some() {
            self.close_run(py, &mut st)?;
        }
        Ok(false)
    }

    /// The internal model (`[controller.model]`) at the current state.
    #[getter]
    fn model(slf: Py<Self>) -> SimModel {
        SimModel { sim: slf }
    }

    /// The scene's own law as a callable `tau = law(obs)` (a fresh instance: its integrators
    /// and filters start at zero and advance once per call; call it once per step).
    fn builtin(slf: Py<Self>, py: Python<'_>) -> PyResult<BuiltinLaw> {
        let this = slf.get();
        let (scene, prepared) = (&this.setup.scene, &this.setup.prepared);
        let law = build_controller(scene, &prepared.model)
            .map_err(|e| run_error(py, RunError::from(e)))?;
        let mapped = if maps_reference_to_joints(scene) {
            Some(
                build_controller_reference(scene, prepared)
                    .map_err(|e| run_error(py, RunError::from(e)))?,
            )
        } else {
            None
        };
        Ok(BuiltinLaw {
            sim: slf.clone_ref(py),
            law: Mutex::new(law),
            mapped,
        })
    }

    /// Number of joints n.
    #[getter]
    fn dof(&self) -> usize {
        self.dof
    }
    /// Control period, s (`plant.dt`).
    #[getter]
    fn dt(&self) -> f64 {
        self.setup.scene.plant.dt
    }
    /// Planned control periods (`plant.duration / plant.dt`); the run records one more row.
    #[getter]
    fn steps(&self, py: Python<'_>) -> usize {
        self.state(py)
            .run
            .as_ref()
            .map(|r| r.planned_steps())
            .unwrap_or(0)
    }
    /// Joint names, in coordinate order.
    #[getter]
    fn joints(&self) -> Vec<String> {
        self.setup.joints()
    }
    /// "rapier" or "analytic".
    #[getter]
    fn plant(&self) -> &'static str {
        match self.setup.kind {
            PlantKind::Rapier => "rapier",
            PlantKind::Analytic => "analytic",
        }
    }
    /// The URDF's effort limits per joint, N m or N (inf where none).
    #[getter]
    fn effort_limits(&self) -> Vec<f64> {
        self.setup
            .prepared
            .model
            .joints
            .iter()
            .map(|j| j.effort)
            .collect()
    }
    /// "joint" or "cartesian": what `obs.ref` is (the scene's `reference.space`).
    #[getter]
    fn reference_space(&self) -> &'static str {
        self.setup.space()
    }
    /// The force target of a force law (`controller.fd` of `force` and `parallel`) as
    /// (the wall's outward normal n (3,), f_d in N along it), else None.
    #[getter]
    fn force_target<'py>(&self, py: Python<'py>) -> PyResult<Option<(Bound<'py, PyAny>, f64)>> {
        match force_target(&self.setup.scene) {
            Some((n, fd)) => Ok(Some((crate::array(py, n.as_slice(), &[3])?, fd))),
            None => Ok(None),
        }
    }
    /// "running", "completed" or "stopped".
    #[getter]
    fn status(&self, py: Python<'_>) -> &'static str {
        self.state(py).status.name()
    }
    /// Why the run stopped, or None.
    #[getter]
    fn reason(&self, py: Python<'_>) -> Option<String> {
        self.state(py).status.reason()
    }
    /// The signal columns given by `signals=`.
    #[getter]
    fn signals(&self) -> Vec<String> {
        self.setup.signals.clone()
    }

    /// The tool's world position at joint positions q (the true robot, at the scene's base).
    fn tool_position<'py>(&self, py: Python<'py>, q: Vec<f64>) -> PyResult<Bound<'py, PyAny>> {
        crate::check_vector(py, "q", &q, &self.setup.joints())?;
        let mut st = self.state(py);
        let p = &self.setup.prepared;
        let x = ee_world(&p.model, &p.base, &mut st.data, &q);
        crate::array(py, x.as_slice(), &[3])
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!(
            "armlab.Simulation({:?}, plant={:?}, dof={}, status={:?})",
            self.setup.scene.name,
            self.plant(),
            self.dof,
            self.status(py)
        )
    }
}

// ---------------------------------------------------------------------------------------------

/// The internal model of a simulation's scene at its current state (`sim.model`), in the world
/// frame like the observation. Each value is computed once per step by the run and shared.
#[pyclass(frozen, module = "armlab")]
pub struct SimModel {
    sim: Py<Simulation>,
}

impl SimModel {
    fn with<'py, T>(
        &self,
        py: Python<'py>,
        f: impl FnOnce(&mut ModelState) -> Result<T, RunError>,
    ) -> PyResult<T> {
        let sim = self.sim.get();
        let mut st = sim.state(py);
        let run = Simulation::running(py, &mut st)?;
        let ms = run.model_state().map_err(|e| run_error(py, e))?;
        f(ms).map_err(|e| run_error(py, e))
    }
}

#[pymethods]
impl SimModel {
    /// M̃(q), (n, n).
    fn mass_matrix<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let m = self.with(py, |ms| Ok(ms.mass_matrix().clone()))?;
        matrix(py, &m)
    }
    /// c̃ = C̃(q, q̇) q̇, (n,).
    fn coriolis<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let c = self.with(py, |ms| Ok(ms.coriolis().clone()))?;
        crate::array(py, c.as_slice(), &[c.len()])
    }
    /// g̃(q), (n,).
    fn gravity<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let g = self.with(py, |ms| Ok(ms.gravity().clone()))?;
        crate::array(py, g.as_slice(), &[g.len()])
    }
    /// The tool's geometric Jacobian in the WORLD frame, (6, n), linear rows first
    /// (`armlab.Model.jacobian` is in the base frame).
    fn jacobian<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let j = self.with(py, |ms| Ok(ms.jacobian().clone()))?;
        matrix(py, &j)
    }
    /// J̇ q̇ of the tool, world, (6,).
    fn jdot_qd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = self.with(py, |ms| Ok(*ms.jdot_qd()))?;
        crate::array(py, v.as_slice(), &[6])
    }
    /// The operational-space inertia Λ of the scene's task.
    fn task_inertia<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let l = self.with(py, |ms| {
            ms.compute_task_inertia()
                .map_err(|e| RunError::bad_input("task_inertia", e.to_string()))?;
            ms.task_inertia()
                .cloned()
                .ok_or_else(|| RunError::Failed("task_inertia: not computed".into()))
        })?;
        matrix(py, &l)
    }
}

// ---------------------------------------------------------------------------------------------

/// The scene's own law as a callable: `tau = law(obs)`.
#[pyclass(frozen, module = "armlab")]
pub struct BuiltinLaw {
    sim: Py<Simulation>,
    law: Mutex<Box<dyn Controller>>,
    /// The joint reference of a law that takes a Cartesian reference through the IK (the
    /// observation's `ref` is the Cartesian one); None: the law takes `obs.ref` as it is.
    mapped: Option<Box<dyn armlab::reference::Reference>>,
}

#[pymethods]
impl BuiltinLaw {
    /// The law's torque for `obs` (an observation of this law's simulation), (n,).
    fn __call__<'py>(
        &self,
        py: Python<'py>,
        obs: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let sim = self.sim.get();
        let n = sim.dof;
        // The observation's values (a caller may hand over an altered copy: its q, q̇, force and
        // reference are what the law sees; the internal model is the run's, at the true state).
        let t: f64 = obs.getattr("t")?.extract()?;
        let mut q = vec![0.0; n];
        let mut qd = vec![0.0; n];
        let mut force = [0.0; 3];
        read_array(py, &obs.getattr("q")?, &[n], "obs.q", &mut q)?;
        read_array(py, &obs.getattr("qd")?, &[n], "obs.qd", &mut qd)?;
        read_array(py, &obs.getattr("force")?, &[3], "obs.force", &mut force)?;
        let mut st = sim.state(py);
        let run = Simulation::running(py, &mut st)?;
        let mut reference = run.observation().reference.clone();
        match &self.mapped {
            Some(joints) => {
                reference = armlab::reference::RefSample::zeros(joints.dim());
                joints.sample_into(t, &mut reference);
            }
            None => {
                let r = obs.getattr("ref")?;
                let m = reference.pos.len();
                read_array(
                    py,
                    &r.getattr("pos")?,
                    &[m],
                    "obs.ref.pos",
                    reference.pos.as_mut_slice(),
                )?;
                read_array(
                    py,
                    &r.getattr("vel")?,
                    &[m],
                    "obs.ref.vel",
                    reference.vel.as_mut_slice(),
                )?;
                read_array(
                    py,
                    &r.getattr("acc")?,
                    &[m],
                    "obs.ref.acc",
                    reference.acc.as_mut_slice(),
                )?;
            }
        }
        let dt = run.dt();
        let mut law = lock(py, &self.law);
        let needs = law.model_needs();
        let model = if needs.dynamics {
            let ms = run.model_state().map_err(|e| run_error(py, e))?;
            if needs.task_inertia {
                ms.compute_task_inertia()
                    .map_err(|e| failure(py, format!("internal model at t = {t} s: {e}")))?;
            }
            Some(&*ms)
        } else {
            None
        };
        let sensors = Sensors {
            t,
            q: &q,
            qd: &qd,
            force: Vector3::from(force),
        };
        let input = ControlInput {
            t,
            dt,
            sensors: &sensors,
            reference: &reference,
            model,
        };
        let mut tau = vec![0.0; n];
        law.compute(&input, &mut tau)
            .map_err(|e| failure(py, format!("{}: {e}", law.name())))?;
        crate::array(py, &tau, &[n])
    }

    /// The law's `controller.kind`.
    #[getter]
    fn name(&self, py: Python<'_>) -> &'static str {
        lock(py, &self.law).name()
    }
}

// ---------------------------------------------------------------------------------------------

/// CPU time of the calling thread, s (what `time.thread_time()` reads on the Python side), so
/// that a shared machine's waiting for a core is not counted on either side.
fn thread_cpu_seconds() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // Safety: a valid out-pointer to a timespec.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// CPU µs of the calling thread per `Run::step_with` of the scene in external mode with a constant torque, timed in Rust
/// (GIL released, same thread) over `steps` steps: the benchmark's baseline for
/// `Simulation.step`.
#[pyfunction]
#[pyo3(signature = (scene, plant, set, tau, steps))]
pub fn _bench_rust_steps(
    py: Python<'_>,
    scene: PathBuf,
    plant: &str,
    set: Vec<String>,
    tau: Vec<f64>,
    steps: usize,
) -> PyResult<f64> {
    let setup = Setup::load(py, scene, Some(plant), set)?;
    let out = py.detach(|| -> Result<f64, RunError> {
        let mut run = setup.build(None, None)?;
        let start = thread_cpu_seconds();
        let mut k = 0;
        while k < steps && !run.is_done() {
            run.step_with(&tau, &[])?;
            k += 1;
        }
        let us = (thread_cpu_seconds() - start) * 1e6 / k.max(1) as f64;
        run.finish()?;
        Ok(us)
    });
    out.map_err(|e| run_error(py, e))
}

/// The force target of the scene's law: `controller.fd` (the force laws') along the outward
/// normal of the scene's one wall (the top face of its one cube), as the laws find it.
pub fn force_target(scene: &Scene) -> Option<(Vector3<f64>, f64)> {
    let fd = scene.controller.fd?;
    let walls: Vec<Vector3<f64>> = scene
        .objects
        .iter()
        .filter_map(|o| match o {
            ObjectConfig::Wall(w) => {
                Some(Unit::new_normalize(Vector3::from(w.normal)).into_inner())
            }
            _ => None,
        })
        .collect();
    match walls.as_slice() {
        [n] => Some((*n, fd)),
        [] => scene
            .objects
            .iter()
            .any(|o| matches!(o, ObjectConfig::Cube(_)))
            .then(|| (Vector3::z(), fd)),
        _ => None,
    }
}
