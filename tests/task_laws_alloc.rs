//! The operational-space and interaction laws allocate nothing per step: each law's `compute`
//! runs under a counting global allocator, with the generic and the closed-form internal model.

mod common;
use common::robot;

use armlab::control::force_filter::ForceFilter;
use armlab::control::interaction::{
    Admittance, ContactSurface, ForceControl, Impedance, NormalForcePi, ParallelForcePosition,
};
use armlab::control::operational_space::{EeTask, OsInverseDynamics, OsPdGravity};
use armlab::control::{ControlInput, Controller};
use armlab::dynamics::{Dynamics, GenericDynamics};
use armlab::plant::Sensors;
use armlab::reference::RefSample;
use nalgebra::{DVector, Isometry3, Vector3};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: forwards every call to the system allocator unchanged; only counts on the way.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Allocations on this thread while `f` runs.
fn allocations_in(mut f: impl FnMut()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

fn laws(closed_form: bool) -> Vec<Box<dyn Controller>> {
    let m = robot("scara3");
    let task = || EeTask::new(m.clone(), Isometry3::identity()).unwrap();
    let model = || -> Box<dyn Dynamics> {
        if closed_form {
            armlab::analytic::closed_form(&m).unwrap()
        } else {
            Box::new(GenericDynamics::new(m.clone()))
        }
    };
    let g = |v: f64| DVector::from_element(3, v);
    let plate = ContactSurface {
        point: Vector3::new(0.6, 0.4, 0.25),
        normal: Vector3::z_axis(),
    };
    let filter = || ForceFilter::new(Some(20.0));
    vec![
        Box::new(OsPdGravity::new(
            "compliance",
            task(),
            Some(model()),
            g(50.0),
            g(10.0),
        )),
        Box::new(OsInverseDynamics::new(task(), model(), g(100.0), g(20.0))),
        Box::new(Impedance::new(
            task(),
            model(),
            g(1.0),
            g(15.0),
            g(50.0),
            filter(),
        )),
        Box::new(Admittance::new(
            task(),
            model(),
            g(1.0),
            g(15.0),
            g(50.0),
            g(2500.0),
            g(100.0),
            filter(),
        )),
        Box::new(ForceControl::new(
            task(),
            model(),
            plate,
            NormalForcePi::new(0.01, 0.5, 1.0),
            g(2500.0),
            g(100.0),
            filter(),
        )),
        Box::new(ParallelForcePosition::new(
            task(),
            model(),
            plate,
            NormalForcePi::new(0.01, 0.5, 1.0),
            g(400.0),
            g(40.0),
            filter(),
        )),
    ]
}

#[test]
fn operational_space_and_interaction_laws_do_not_allocate_per_step() {
    let sensors = Sensors {
        t: 0.0,
        q: &[0.1, 1.2, 0.45],
        qd: &[0.2, -0.1, 0.05],
        force: Vector3::new(0.1, -0.2, 0.8),
    };
    let reference = RefSample {
        pos: DVector::from_vec(vec![0.55, 0.45, 0.27]),
        vel: DVector::from_vec(vec![0.01, 0.0, -0.01]),
        acc: DVector::from_vec(vec![0.0, 0.1, 0.0]),
    };
    // The counter counts: a test that cannot see allocations would pass vacuously.
    assert!(allocations_in(|| drop(std::hint::black_box(vec![1.0f64; 4]))) >= 1);
    let mut tau = [0.0; 3];
    let mut checked = 0;
    for closed_form in [false, true] {
        for mut law in laws(closed_form) {
            let mut step = |k: usize| {
                let input = ControlInput {
                    t: k as f64 * 1e-3,
                    dt: 1e-3,
                    sensors: &sensors,
                    reference: &reference,
                };
                law.compute(&input, &mut tau).unwrap();
            };
            // The first steps may initialise state (filters, the admittance frame).
            for k in 0..10 {
                step(k);
            }
            let n = allocations_in(|| (10..1010).for_each(&mut step));
            assert_eq!(
                n,
                0,
                "{} (closed form: {closed_form}): {n} allocations in 1000 steps",
                law.name()
            );
            assert!(tau.iter().all(|t| t.is_finite()));
            checked += 1;
        }
    }
    assert_eq!(checked, 12);
}
