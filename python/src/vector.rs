//! `armlab.VectorSimulation`: n worlds of one scene, each with its own overrides, stepped
//! together by the calling thread and helper threads (python/src/team.rs) with the GIL
//! released. A world that ends or fails is reported per world and the others go on.

use crate::observe::{Layout, Store, VectorObservation};
use crate::sim::{check_finite, read_array, Closed, Setup, Status};
use crate::team::Team;
use crate::{failure, input_error, run_error, set_args};
use armlab::record::summary_json;
use armlab::run::{Run, RunError};
use pyo3::prelude::*;
use pyo3::types::{PyList, PyTuple};
use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard};

struct World {
    setup: Setup,
    run: Option<Run<'static>>,
    status: Status,
    /// A failure of the library (not of the physics): the world is out, the others go on.
    failed: Option<String>,
    closed: Option<Result<Closed, String>>,
    /// This world's observation in layout order, written by its step (GIL released).
    row: Vec<f64>,
}

impl World {
    fn done(&self) -> bool {
        self.failed.is_some()
            || self.status != Status::Running
            || self.run.as_ref().is_none_or(|r| r.is_done())
    }

    fn status_name(&self) -> &'static str {
        if self.failed.is_some() {
            "failed"
        } else {
            self.status.name()
        }
    }

    fn step(&mut self, tau: &[f64], layout: Layout) {
        if self.done() {
            return;
        }
        let run = self.run.as_mut().expect("not done");
        match run.step_with(tau, &[]) {
            Ok(outcome) => {
                self.status = Status::after(&outcome, run.is_done());
                layout.write(run.observation(), &mut self.row);
            }
            Err(e) => self.failed = Some(e.to_string()),
        }
    }

    fn close(&mut self) {
        if self.closed.is_some() {
            return;
        }
        self.closed = Some(match self.run.take() {
            Some(run) => run
                .finish()
                .map(|done| Closed {
                    json: summary_json(&done.summary),
                    summary: done.summary,
                    trace: None,
                })
                .map_err(|e| e.to_string()),
            None => Err(self
                .failed
                .clone()
                .unwrap_or_else(|| "the world has no run".to_string())),
        });
    }
}

struct State {
    worlds: Vec<World>,
    store: Option<Store>,
    started: bool,
    tau: Vec<f64>,
}

/// n worlds of one scene stepped together: `reset()`, then `step(tau)` with tau (n, dof)
/// until `obs.done.all()`, then `close()` (a list of n summaries).
#[pyclass(frozen, module = "armlab")]
pub struct VectorSimulation {
    state: Mutex<State>,
    n: usize,
    dof: usize,
    team: Team,
    space: &'static str,
}

impl VectorSimulation {
    fn state(&self, py: Python<'_>) -> MutexGuard<'_, State> {
        crate::sim::lock(py, &self.state)
    }

    fn observe(&self, py: Python<'_>, st: &mut State) -> PyResult<VectorObservation> {
        let first = st
            .worlds
            .iter_mut()
            .find_map(|w| w.run.as_mut())
            .ok_or_else(|| failure(py, "every world failed"))?;
        let layout = Layout::of(first.observation());
        if st.store.as_ref().map(|s| s.layout()) != Some(layout) {
            st.store = Some(Store::new(py, layout, self.n, true, self.space)?);
        }
        let store = st.store.as_ref().expect("made above");
        for (i, w) in st.worlds.iter().enumerate() {
            store.put(py, i, &w.row);
            store.put_done(py, i, w.done());
        }
        Ok(VectorObservation::new(store.views.clone(), sensed(st)))
    }

    /// `f(i, world i)` for every world, on the team's threads (each world on one thread). A
    /// panic in one world's call fails that world only.
    fn run_parallel<F>(&self, worlds: &mut [World], f: F)
    where
        F: Fn(usize, &mut World) + Sync,
    {
        struct Worlds(*mut World);
        // Safety: every index is handed to exactly one thread (Team::run), so the worlds
        // reached through the pointer are disjoint; the slice outlives the call.
        unsafe impl Sync for Worlds {}
        let base = Worlds(worlds.as_mut_ptr());
        let base = &base;
        self.team.run(worlds.len(), &|i| {
            // Safety: see `Worlds`.
            let w = unsafe { &mut *base.0.add(i) };
            let done = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| f(i, &mut *w)));
            if done.is_err() {
                w.failed = Some("internal error (a panic) in this world's step".into());
            }
        });
    }
}

#[pymethods]
impl VectorSimulation {
    /// `set`: one dict of overrides for every world, or a list of n (one per world).
    /// `threads`: how many threads step the worlds, the calling one included (default: one per
    /// core; 1 steps them one after another in the calling thread).
    #[new]
    #[pyo3(signature = (scene, n, plant=None, set=None, threads=None))]
    fn new(
        py: Python<'_>,
        scene: PathBuf,
        n: usize,
        plant: Option<&str>,
        set: Option<&Bound<'_, PyAny>>,
        threads: Option<usize>,
    ) -> PyResult<Self> {
        if n == 0 {
            return Err(input_error(py, "n: expected at least one world, got 0"));
        }
        let sets: Vec<Vec<String>> = match set {
            Some(s) if s.is_instance_of::<PyList>() || s.is_instance_of::<PyTuple>() => {
                let items: Vec<Bound<'_, PyAny>> = s.try_iter()?.collect::<PyResult<_>>()?;
                if items.len() != n {
                    return Err(input_error(
                        py,
                        format!(
                            "set: expected {n} override dicts (one per world), got {}",
                            items.len()
                        ),
                    ));
                }
                items
                    .iter()
                    .map(|s| set_args(py, Some(s)))
                    .collect::<PyResult<_>>()?
            }
            other => vec![set_args(py, other)?; n],
        };
        let mut worlds = Vec::with_capacity(n);
        let mut dof = None;
        let mut space = "joint";
        for (i, set) in sets.into_iter().enumerate() {
            let setup = Setup::load(py, scene.clone(), plant, set).map_err(|e| prefix(py, e, i))?;
            let d = setup.prepared.model.dof();
            if *dof.get_or_insert(d) != d {
                return Err(input_error(
                    py,
                    format!("world {i}: {d} joints, world 0 has {}", dof.unwrap_or(0)),
                ));
            }
            space = setup.space();
            worlds.push(World {
                setup,
                run: None,
                status: Status::Running,
                failed: None,
                closed: None,
                row: Vec::new(),
            });
        }
        let threads = match threads {
            Some(0) => return Err(input_error(py, "threads: expected at least 1, got 0")),
            Some(t) => t,
            None => std::thread::available_parallelism().map_or(1, |n| n.get()),
        };
        let team = Team::new(threads - 1).map_err(|e| failure(py, e.to_string()))?;
        let dof = dof.unwrap_or(0);
        Ok(VectorSimulation {
            state: Mutex::new(State {
                worlds,
                store: None,
                started: false,
                tau: vec![0.0; n * dof],
            }),
            n,
            dof,
            team,
            space,
        })
    }

    /// Starts every world at t = 0 and returns the first observations.
    fn reset(&self, py: Python<'_>) -> PyResult<VectorObservation> {
        let mut guard = self.state(py);
        let st = &mut *guard;
        let errors: Mutex<Vec<(usize, RunError)>> = Mutex::new(Vec::new());
        py.detach(|| {
            self.run_parallel(&mut st.worlds, |i, w| {
                w.run = None;
                w.closed = None;
                w.failed = None;
                match w.setup.build(None, None) {
                    Ok(mut run) => {
                        w.status = if run.is_done() {
                            Status::Completed
                        } else {
                            Status::Running
                        };
                        let layout = Layout::of(run.observation());
                        w.row.resize(layout.width(), 0.0);
                        layout.write(run.observation(), &mut w.row);
                        w.run = Some(run);
                    }
                    Err(e) => errors
                        .lock()
                        .unwrap_or_else(|p| p.into_inner())
                        .push((i, e)),
                }
            })
        });
        let mut errors = errors.into_inner().unwrap_or_else(|p| p.into_inner());
        if let Some((i, e)) = errors.drain(..).min_by_key(|(i, _)| *i) {
            return Err(prefix(py, run_error(py, e), i));
        }
        st.started = true;
        st.store = None;
        self.observe(py, st)
    }

    /// Applies tau ((n, dof)) for one control period in every world still running (the rows
    /// of ended worlds are ignored) and returns the observations. A wrong shape or a
    /// non-finite value in a running world: InputError, no world stepped.
    fn step(&self, py: Python<'_>, tau: &Bound<'_, PyAny>) -> PyResult<VectorObservation> {
        let mut guard = self.state(py);
        let st = &mut *guard;
        if !st.started {
            return Err(input_error(
                py,
                "reset() the simulation before the first step",
            ));
        }
        read_array(py, tau, &[self.n, self.dof], "tau", &mut st.tau)?;
        for (i, w) in st.worlds.iter().enumerate() {
            let row = &st.tau[i * self.dof..(i + 1) * self.dof];
            if !w.done() && row.iter().any(|v| !v.is_finite()) {
                check_finite(py, &format!("tau[{i}]"), row)?;
            }
        }
        let layout = st
            .store
            .as_ref()
            .map(|s| s.layout())
            .ok_or_else(|| failure(py, "no observation"))?;
        let raw = st.store.as_ref().map(|s| s.raw(py));
        let (worlds, tau, dof) = (&mut st.worlds, &st.tau, self.dof);
        py.detach(|| {
            self.run_parallel(worlds, |i, w| {
                w.step(&tau[i * dof..(i + 1) * dof], layout);
                // Each world's observation into the arrays on the thread that stepped it.
                if let Some(raw) = &raw {
                    raw.put(i, &w.row, w.done());
                }
            })
        });
        match &st.store {
            Some(store) => Ok(VectorObservation::new(store.views.clone(), sensed(st))),
            None => self.observe(py, st),
        }
    }

    /// The current observations.
    fn observation(&self, py: Python<'_>) -> PyResult<VectorObservation> {
        let mut st = self.state(py);
        if !st.started {
            return Err(input_error(py, "reset() the simulation first"));
        }
        self.observe(py, &mut st)
    }

    /// Ends every world and returns their summary dicts (None for a world that failed; its
    /// error is in `reasons`).
    fn close<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyAny>>> {
        let mut guard = self.state(py);
        let st = &mut *guard;
        py.detach(|| self.run_parallel(&mut st.worlds, |_, w| w.close()));
        st.worlds
            .iter()
            .map(|w| match &w.closed {
                Some(Ok(c)) => crate::json_value(py, &c.json),
                _ => Ok(py.None().into_bound(py)),
            })
            .collect()
    }

    /// Each world's state: "running", "completed", "stopped" or "failed".
    #[getter]
    fn status(&self, py: Python<'_>) -> Vec<&'static str> {
        self.state(py)
            .worlds
            .iter()
            .map(|w| w.status_name())
            .collect()
    }

    /// Why each world stopped or failed (None where it did not).
    #[getter]
    fn reasons(&self, py: Python<'_>) -> Vec<Option<String>> {
        self.state(py)
            .worlds
            .iter()
            .map(|w| {
                w.failed
                    .clone()
                    .or_else(|| w.status.reason())
                    .or_else(|| w.closed.as_ref().and_then(|c| c.as_ref().err().cloned()))
            })
            .collect()
    }

    #[getter]
    fn n(&self) -> usize {
        self.n
    }

    #[getter]
    fn dof(&self) -> usize {
        self.dof
    }

    fn __len__(&self) -> usize {
        self.n
    }
}

/// `e` with "world i: " in front of its message, same class.
fn prefix(py: Python<'_>, e: PyErr, i: usize) -> PyErr {
    let text = format!("world {i}: {}", e.value(py));
    if e.is_instance_of::<pyo3::exceptions::PyValueError>(py) {
        input_error(py, text)
    } else {
        failure(py, text)
    }
}

/// Whether some world's scene models sensors (its observation is not the true state).
fn sensed(st: &State) -> bool {
    st.worlds
        .iter()
        .any(|w| w.run.as_ref().is_some_and(|r| r.has_sensor_models()))
}
