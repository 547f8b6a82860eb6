//! The simulation loop.
