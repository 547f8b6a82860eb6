//! The observation arrays handed to Python: numpy views of one `bytearray` per simulation that
//! Rust overwrites in place every step (made once at `reset`, so a step allocates no array).
//!
//! The abi3-py39 build has no buffer protocol in the limited API (`PyBuffer` needs 3.11), but a
//! `bytearray`'s memory is reachable through `PyByteArray_AsString`, which the limited API has:
//! `numpy.frombuffer(bytearray)` views that memory (numpy holds a buffer export on it, so the
//! bytearray can no longer be resized and its memory stays where it is), and Rust writes the f64
//! values into it with the GIL held.
//!
//! Layout, field by field (so that every field of n worlds is one contiguous (n, ...) block):
//! `t`, `q` (dof), `qd` (dof), `ee_pos` (3), `ee_rot` (3×3, row-major), `ee_vel` (6), `force`
//! (3), `object_forces` (objects × 3), `ref.pos`, `ref.vel`, `ref.acc` (m each), `ref.rotation`
//! (3×3, when the reference has an orientation path).

use armlab::run::Observation as RunObservation;
use pyo3::prelude::*;
use pyo3::types::{PyByteArray, PyDict, PySlice};
use std::sync::Arc;

/// Sizes of one world's fields, in the order of the layout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    pub dof: usize,
    pub objects: usize,
    /// The reference's dimension m.
    pub m: usize,
    pub rotation: bool,
}

const FIELDS: usize = 12;

impl Layout {
    pub fn of(o: &RunObservation) -> Self {
        Layout {
            dof: o.q.len(),
            objects: o.object_forces.len(),
            m: o.reference.pos.len(),
            rotation: o.reference.orientation.is_some(),
        }
    }

    fn sizes(&self) -> [usize; FIELDS] {
        let (n, m) = (self.dof, self.m);
        let rot = if self.rotation { 9 } else { 0 };
        [1, n, n, 3, 9, 6, 3, 3 * self.objects, m, m, m, rot]
    }

    /// f64 values per world.
    pub fn width(&self) -> usize {
        self.sizes().iter().sum()
    }

    /// Writes one world's observation in layout order into `out` (length [`Layout::width`]).
    pub fn write(&self, o: &RunObservation, out: &mut [f64]) {
        let mut i = 0;
        let mut put = |v: f64| {
            out[i] = v;
            i += 1;
        };
        put(o.t);
        o.q.iter().for_each(|v| put(*v));
        o.qd.iter().for_each(|v| put(*v));
        o.ee_pos.iter().for_each(|v| put(*v));
        for r in 0..3 {
            for c in 0..3 {
                put(o.ee_rot[(r, c)]);
            }
        }
        o.ee_vel.iter().for_each(|v| put(*v));
        o.force.iter().for_each(|v| put(*v));
        for f in &o.object_forces {
            f.iter().for_each(|v| put(*v));
        }
        let r = &o.reference;
        let m = self.m;
        // A sample of another length (it does not happen within one run) reads as NaN.
        for vec in [&r.pos, &r.vel, &r.acc] {
            for k in 0..m {
                put(vec.get(k).copied().unwrap_or(f64::NAN));
            }
        }
        if self.rotation {
            match &r.orientation {
                Some(s) => {
                    let rot = s.rotation.to_rotation_matrix();
                    for row in 0..3 {
                        for col in 0..3 {
                            put(rot[(row, col)]);
                        }
                    }
                }
                None => (0..9).for_each(|_| put(f64::NAN)),
            }
        }
    }
}

/// The numpy arrays of one or n worlds and the bytearray behind them.
pub struct Store {
    bytes: Py<PyByteArray>,
    flags: Option<Py<PyByteArray>>,
    layout: Layout,
    worlds: usize,
    pub views: Arc<Views>,
}

/// The arrays an observation shows (shared by every observation of one reset).
pub struct Views {
    pub t: Py<PyAny>,
    pub q: Py<PyAny>,
    pub qd: Py<PyAny>,
    pub ee_pos: Py<PyAny>,
    pub ee_rot: Py<PyAny>,
    pub ee_vel: Py<PyAny>,
    pub force: Py<PyAny>,
    pub object_forces: Py<PyAny>,
    pub reference: Py<Reference>,
    /// `done` of each world (vector simulations only).
    pub done: Option<Py<PyAny>>,
}

impl Store {
    /// Arrays for `worlds` worlds (`vector`: with the leading n axis, else without).
    pub fn new(
        py: Python<'_>,
        layout: Layout,
        worlds: usize,
        vector: bool,
        space: &str,
    ) -> PyResult<Store> {
        let width = layout.width();
        let bytes = PyByteArray::new(py, &vec![0u8; 8 * width * worlds]);
        let numpy = py.import("numpy")?;
        let flat = numpy.getattr("frombuffer")?.call1((&bytes, "float64"))?;
        let sizes = layout.sizes();
        let readonly = PyDict::new(py);
        readonly.set_item("write", false)?;
        let mut start = 0;
        let mut views: Vec<Py<PyAny>> = Vec::with_capacity(FIELDS);
        let shapes: [&[usize]; FIELDS] = [
            &[],
            &[layout.dof],
            &[layout.dof],
            &[3],
            &[3, 3],
            &[6],
            &[3],
            &[layout.objects, 3],
            &[layout.m],
            &[layout.m],
            &[layout.m],
            &[3, 3],
        ];
        for (field, (size, shape)) in sizes.iter().zip(shapes).enumerate() {
            let end = start + size * worlds;
            if field == 11 && !layout.rotation {
                // No orientation path: `ref.rotation` is None.
                views.push(py.None());
                continue;
            }
            let slice = PySlice::new(py, start as isize, end as isize, 1);
            let mut full: Vec<usize> = Vec::with_capacity(3);
            if vector {
                full.push(worlds);
            }
            full.extend_from_slice(shape);
            let view = flat.get_item(slice)?.call_method1("reshape", (full,))?;
            view.call_method("setflags", (), Some(&readonly))?;
            views.push(view.unbind());
            start = end;
        }
        let rotation = if layout.rotation {
            views[11].clone_ref(py)
        } else {
            py.None()
        };
        let reference = Py::new(
            py,
            Reference {
                pos: views[8].clone_ref(py),
                vel: views[9].clone_ref(py),
                acc: views[10].clone_ref(py),
                rotation,
                space: space.to_string(),
            },
        )?;
        let (flags, done) = if vector {
            let flags = PyByteArray::new(py, &vec![0u8; worlds]);
            let done = numpy.getattr("frombuffer")?.call1((&flags, "bool"))?;
            done.call_method("setflags", (), Some(&readonly))?;
            (Some(flags.unbind()), Some(done.unbind()))
        } else {
            (None, None)
        };
        let mut it = views.into_iter();
        let mut next = || it.next().expect("one view per field");
        let views = Views {
            t: next(),
            q: next(),
            qd: next(),
            ee_pos: next(),
            ee_rot: next(),
            ee_vel: next(),
            force: next(),
            object_forces: next(),
            reference,
            done,
        };
        Ok(Store {
            bytes: bytes.unbind(),
            flags,
            layout,
            worlds,
            views: Arc::new(views),
        })
    }

    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// Copies one world's values (layout order, [`Layout::write`]) into the arrays.
    pub fn put(&self, py: Python<'_>, world: usize, values: &[f64]) {
        let bytes = self.bytes.bind(py);
        // Safety: the GIL is held and nothing else borrows the bytearray's memory from Rust;
        // its length never changes (numpy's export forbids resizing, and so does this code).
        let memory = unsafe { bytes.as_bytes_mut() };
        // The values as their bytes (any f64 is 8 valid bytes): one copy per field.
        // Safety: a f64 slice viewed as bytes, same memory and lifetime.
        let bytes: &[u8] =
            unsafe { std::slice::from_raw_parts(values.as_ptr().cast::<u8>(), 8 * values.len()) };
        let mut start = 0;
        let mut at = 0;
        for size in self.layout.sizes() {
            let dst = 8 * (start + world * size);
            memory[dst..dst + 8 * size].copy_from_slice(&bytes[8 * at..8 * (at + size)]);
            at += size;
            start += size * self.worlds;
        }
    }

    /// The arrays' memory for writers on other threads ([`RawStore`]), while the GIL is held.
    pub fn raw(&self, py: Python<'_>) -> RawStore {
        // Safety: as in `put`; the pointers stay valid while `self` keeps the bytearrays alive
        // and their lengths fixed.
        let memory = unsafe { self.bytes.bind(py).as_bytes_mut() };
        let flags = self
            .flags
            .as_ref()
            .map(|f| unsafe { f.bind(py).as_bytes_mut() }.as_mut_ptr());
        RawStore {
            memory: memory.as_mut_ptr(),
            len: memory.len(),
            flags,
            layout: self.layout,
            worlds: self.worlds,
        }
    }

    /// Sets world `world`'s `done` flag (vector simulations).
    pub fn put_done(&self, py: Python<'_>, world: usize, done: bool) {
        if let Some(flags) = &self.flags {
            // Safety: as in `put`.
            let memory = unsafe { flags.bind(py).as_bytes_mut() };
            memory[world] = u8::from(done);
        }
    }
}

/// The reference sample at the observation's time: `pos`, `vel`, `acc` ((m,): joint space,
/// or the tool's world position for a Cartesian reference, as `space` says) and `rotation`
/// (R_d, 3×3 world, for a pose path; else None).
#[pyclass(frozen, module = "armlab")]
pub struct Reference {
    #[pyo3(get)]
    pos: Py<PyAny>,
    #[pyo3(get)]
    vel: Py<PyAny>,
    #[pyo3(get)]
    acc: Py<PyAny>,
    #[pyo3(get)]
    rotation: Py<PyAny>,
    /// "joint" or "cartesian".
    #[pyo3(get)]
    space: String,
}

#[pymethods]
impl Reference {
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!(
            "armlab.Reference(space={:?}, pos={})",
            self.space,
            self.pos.bind(py).repr()?
        ))
    }
}

/// The state of a simulation at t = k·dt, what row k of its CSV records (step k's torque
/// aside). Its arrays are overwritten by the next step of the same simulation: copy what you
/// keep (`obs.q.copy()`); they are read-only.
#[pyclass(frozen, module = "armlab")]
pub struct Observation {
    /// Time, s.
    #[pyo3(get)]
    t: f64,
    /// The run has ended: this is its final state (or it stopped); `step` would raise.
    #[pyo3(get)]
    done: bool,
    views: Arc<Views>,
    /// The true state's views when the scene models sensors (else the views are the truth).
    true_views: Option<Arc<Views>>,
}

impl Observation {
    /// What the law senses at `t`; `true_views` the true state when it differs.
    pub fn new(t: f64, done: bool, views: Arc<Views>, true_views: Option<Arc<Views>>) -> Self {
        Observation {
            t,
            done,
            views,
            true_views,
        }
    }
}

#[pymethods]
impl Observation {
    /// Joint positions, rad or m, (n,).
    #[getter]
    fn q(&self, py: Python<'_>) -> Py<PyAny> {
        self.views.q.clone_ref(py)
    }
    /// Joint velocities, (n,).
    #[getter]
    fn qd(&self, py: Python<'_>) -> Py<PyAny> {
        self.views.qd.clone_ref(py)
    }
    /// Tool position, world, m, (3,).
    #[getter]
    fn ee_pos(&self, py: Python<'_>) -> Py<PyAny> {
        self.views.ee_pos.clone_ref(py)
    }
    /// Tool orientation, world, (3, 3).
    #[getter]
    fn ee_rot(&self, py: Python<'_>) -> Py<PyAny> {
        self.views.ee_rot.clone_ref(py)
    }
    /// Tool twist, world, linear first, (6,).
    #[getter]
    fn ee_vel(&self, py: Python<'_>) -> Py<PyAny> {
        self.views.ee_vel.clone_ref(py)
    }
    /// Total contact force on the robot, world, N, (3,) (the CSV's f columns).
    #[getter]
    fn force(&self, py: Python<'_>) -> Py<PyAny> {
        self.views.force.clone_ref(py)
    }
    /// The force the robot receives from each scene object, world, N, (objects, 3).
    #[getter]
    fn object_forces(&self, py: Python<'_>) -> Py<PyAny> {
        self.views.object_forces.clone_ref(py)
    }
    /// The reference sample at `t`.
    #[getter(r#ref)]
    fn reference(&self, py: Python<'_>) -> Py<Reference> {
        self.views.reference.clone_ref(py)
    }
    /// The true state: what the plant is doing, where `[sensors]` makes what the law sees
    /// differ; without sensor models, the observation itself.
    #[getter(r#true)]
    fn true_state(slf: Py<Self>, py: Python<'_>) -> PyResult<Py<Self>> {
        let this = slf.get();
        match &this.true_views {
            Some(views) => Py::new(py, Observation::new(this.t, this.done, views.clone(), None)),
            None => Ok(slf),
        }
    }
    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!(
            "armlab.Observation(t={}, q={}, done={})",
            self.t,
            self.views.q.bind(py).repr()?,
            if self.done { "True" } else { "False" }
        ))
    }
}

/// The observations of n worlds: the fields of [`Observation`] with a leading n axis; `t` and
/// `done` are (n,) arrays too. Overwritten by the next step, like an `Observation`'s.
#[pyclass(frozen, module = "armlab")]
pub struct VectorObservation {
    views: Arc<Views>,
    /// Some world's scene models sensors: the views are what the laws see, not the truth.
    sensed: bool,
}

impl VectorObservation {
    /// The worlds' observations; `sensed` when a scene models sensors.
    pub fn new(views: Arc<Views>, sensed: bool) -> Self {
        VectorObservation { views, sensed }
    }
}

#[pymethods]
impl VectorObservation {
    /// Time of each world, s, (n,).
    #[getter]
    fn t(&self, py: Python<'_>) -> Py<PyAny> {
        self.views.t.clone_ref(py)
    }
    /// Whether each world has ended (completed, stopped or failed), bool (n,).
    #[getter]
    fn done(&self, py: Python<'_>) -> Py<PyAny> {
        match &self.views.done {
            Some(d) => d.clone_ref(py),
            None => py.None(),
        }
    }
    #[getter]
    fn q(&self, py: Python<'_>) -> Py<PyAny> {
        self.views.q.clone_ref(py)
    }
    #[getter]
    fn qd(&self, py: Python<'_>) -> Py<PyAny> {
        self.views.qd.clone_ref(py)
    }
    #[getter]
    fn ee_pos(&self, py: Python<'_>) -> Py<PyAny> {
        self.views.ee_pos.clone_ref(py)
    }
    #[getter]
    fn ee_rot(&self, py: Python<'_>) -> Py<PyAny> {
        self.views.ee_rot.clone_ref(py)
    }
    #[getter]
    fn ee_vel(&self, py: Python<'_>) -> Py<PyAny> {
        self.views.ee_vel.clone_ref(py)
    }
    #[getter]
    fn force(&self, py: Python<'_>) -> Py<PyAny> {
        self.views.force.clone_ref(py)
    }
    #[getter]
    fn object_forces(&self, py: Python<'_>) -> Py<PyAny> {
        self.views.object_forces.clone_ref(py)
    }
    #[getter(r#ref)]
    fn reference(&self, py: Python<'_>) -> Py<Reference> {
        self.views.reference.clone_ref(py)
    }
    /// The true state, where it is the observation (no `[sensors]` model); with sensor models
    /// a vector of worlds keeps only what the laws see: an ArmlabError.
    #[getter(r#true)]
    fn true_state(slf: Py<Self>, py: Python<'_>) -> PyResult<Py<Self>> {
        if slf.get().sensed {
            return Err(crate::failure(
                py,
                "VectorSimulation keeps what the laws sense, not the true state, when [sensors] models a channel: use a Simulation, or the CSV's q*, qd*, f_* columns",
            ));
        }
        Ok(slf)
    }
}

/// A [`Store`]'s memory, written by the threads that step the worlds, each into its own world's
/// slots, while the calling thread has released the GIL and waits for them: the copy of 64
/// observations then runs in parallel instead of after the steps. Valid for one `step` call (the
/// store outlives it and never resizes); a Python thread reading the arrays during that call
/// reads them half-written, as it would during any in-place update.
pub struct RawStore {
    memory: *mut u8,
    len: usize,
    flags: Option<*mut u8>,
    layout: Layout,
    worlds: usize,
}

// Safety: every writer writes the disjoint slots of its own world (see `put`).
unsafe impl Send for RawStore {}
unsafe impl Sync for RawStore {}

impl RawStore {
    /// [`Store::put`] and [`Store::put_done`] for world `world`, from the thread stepping it.
    pub fn put(&self, world: usize, values: &[f64], done: bool) {
        let total: usize = self.layout.sizes().iter().sum();
        if world >= self.worlds || values.len() < total || 8 * total * self.worlds > self.len {
            // A world that never observed (its run failed to build) keeps its slots.
            return;
        }
        let mut start = 0;
        let mut at = 0;
        for size in self.layout.sizes() {
            let dst = 8 * (start + world * size);
            // Safety: in bounds (the sizes fit the memory, checked above); world `world`'s
            // slots, written by this thread only during the call.
            unsafe {
                std::ptr::copy_nonoverlapping(
                    values.as_ptr().add(at).cast::<u8>(),
                    self.memory.add(dst),
                    8 * size,
                );
            }
            at += size;
            start += size * self.worlds;
        }
        if let Some(flags) = self.flags {
            // Safety: one byte per world (world < worlds, checked above), this world's.
            unsafe { *flags.add(world) = u8::from(done) };
        }
    }
}
