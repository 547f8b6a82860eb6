//! Marks the time a thread spends inside a rapier step ([`super::RapierWorld::step`]), so that an allocation counter (the
//! test tests/alloc.rs) can tell the engine's allocations from armlab's. rapier 0.36 allocates in
//! its multibody solver every step (multibody.rs: "TODO: avoid allocation inside LU"); armlab's
//! loop must allocate nothing.

use std::cell::Cell;

thread_local! {
    // Const-initialised and without a destructor: reading it allocates nothing, so a global
    // allocator may call it.
    static DEPTH: Cell<u32> = const { Cell::new(0) };
}

/// Whether the current thread is inside [`super::RapierWorld::step`] (rapier calls only).
pub fn inside_engine_step() -> bool {
    DEPTH.with(|d| d.get() > 0)
}

/// Held while rapier steps; dropping it leaves the scope (also on unwinding).
pub struct EngineStepScope(());

impl EngineStepScope {
    /// Enters the scope on this thread (scopes nest).
    pub fn enter() -> Self {
        DEPTH.with(|d| d.set(d.get() + 1));
        EngineStepScope(())
    }
}

impl Drop for EngineStepScope {
    fn drop(&mut self) {
        DEPTH.with(|d| d.set(d.get().saturating_sub(1)));
    }
}
