//! Plants: the rapier world and the analytic integrator behind one trait.
