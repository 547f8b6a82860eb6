#!/usr/bin/env python3
"""What stepping armlab from Python costs, in one process:

    scripts/python_step_bench.py [--steps N] [--batches B] [--long-steps N]

1. `obs = sim.step(tau)` from Python with a constant torque on planar2 (scenes/planar2_free_fall
   .toml's robot, no objects), analytic and rapier plants: time per call, minus the same scene's
   `Run::step_with` timed in Rust through the library API in the same process
   (`armlab._armlab._bench_rust_steps`, a loop in Rust without Python), and beside them MuJoCo's
   `mujoco.mj_step(m, d)` called once per step from Python on the same URDF (Euler, dt = 1 ms,
   contacts off, the same constant joint torque in `qfrc_applied`). The target: overhead <= 5 µs.
2. `VectorSimulation` with n = 64 planar2 worlds (rapier and analytic): steps per second of the
   64 worlds stepped together on the thread pool (all cores) against the same 64 worlds stepped
   one after another in one thread (`threads=1`, same Rust loop), and against 64 Python
   `Simulation.step` calls. The target on 2 cores: >= 1.7x.
3. Peak RSS of a 1e6-step `Simulation` with `csv=` against a 1e4-step one (each in a fresh
   process: the maximum resident set of the child). The target: within 1.2x.

Part 1 times CPU time of the stepping thread on both sides (time.thread_time in Python,
CLOCK_THREAD_CPUTIME_ID in Rust: the same thread, the Rust loop runs with the GIL released), so
that a shared machine's waiting for a core is not counted; part 2 is wall-clock
(time.perf_counter: a thread pool's gain is in elapsed time). Each figure is the median (and the
best) of B batches, the Python and the Rust batches interleaved so that load falls on both alike.
The load average is printed first: on a busy machine the 2-core speed-up is a floor.
Needs the package installed (scripts/test.sh's step 3) and, for the MuJoCo column, mujoco
(python/requirements-test.txt).
"""

import argparse
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import armlab
from armlab import _armlab

ROOT = pathlib.Path(__file__).resolve().parent.parent
SCENE = str(ROOT / "scenes/planar2_free_fall.toml")
TAU = [0.5, -0.25]


def stats(values):
    return statistics.median(values), min(values)


def python_steps(plant, steps):
    """µs per `obs = sim.step(tau)` call over `steps` calls."""
    sets = {"plant.duration": steps * 0.001}
    with armlab.Simulation(SCENE, plant=plant, set=sets) as sim:
        tau = np.array(TAU)
        obs = sim.reset()
        step = sim.step
        t0 = time.thread_time()
        for _ in range(steps):
            obs = step(tau)
        elapsed = time.thread_time() - t0
        assert obs.done
    return elapsed / steps * 1e6


def rust_steps(plant, steps):
    return _armlab._bench_rust_steps(SCENE, plant, ["plant.duration=%r" % (steps * 0.001)],
                                     TAU, steps)


def mujoco_steps(steps):
    try:
        import mujoco
    except ImportError:
        return None
    m = mujoco.MjModel.from_xml_path(str(ROOT / "urdf/planar2.urdf"))
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    m.opt.timestep = 1e-3
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    d = mujoco.MjData(m)
    d.qfrc_applied[:] = TAU
    mj_step = mujoco.mj_step
    t0 = time.thread_time()
    for _ in range(steps):
        mj_step(m, d)
    return (time.thread_time() - t0) / steps * 1e6


def step_overhead(args):
    print(f"\n1. Simulation.step from Python, planar2, constant torque, {args.steps} steps, "
          f"{args.batches} batches (µs per step: median / min)")
    rows = []
    for plant in ("analytic", "rapier"):
        py, rs = [], []
        for _ in range(args.batches):
            py.append(python_steps(plant, args.steps))
            rs.append(rust_steps(plant, args.steps))
        (pm, pn), (rm, rn) = stats(py), stats(rs)
        over = [p - r for p, r in zip(py, rs)]
        om, on = stats(over)
        rows.append((plant, pm, pn, rm, rn, om, on))
        print(f"  {plant:8s} Python sim.step {pm:7.3f} / {pn:7.3f}   Rust Run::step_with "
              f"{rm:7.3f} / {rn:7.3f}   overhead {om:6.3f} / {on:6.3f}  "
              f"({'within' if om <= 5.0 else 'OVER'} 5 µs)")
    mj = [mujoco_steps(args.steps) for _ in range(args.batches)]
    if mj[0] is not None:
        mm, mn = stats(mj)
        print(f"  MuJoCo mujoco.mj_step(m, d) from Python, same URDF: {mm:7.3f} / {mn:7.3f}")
    else:
        print("  MuJoCo: not installed")
    return rows


def vector_speed(args):
    n = 64
    steps = args.vector_steps
    print(f"\n2. VectorSimulation, n = {n} planar2 worlds, {steps} steps, {args.batches} batches "
          f"(world-steps per second: median / max)")
    tau = np.tile(TAU, (n, 1))
    sets = {"plant.duration": steps * 0.001}
    for plant in ("rapier", "analytic"):
        def rate(threads):
            vec = armlab.VectorSimulation(SCENE, n, plant=plant, set=sets, threads=threads)
            vec.reset()
            t0 = time.perf_counter()
            for _ in range(steps):
                vec.step(tau)
            elapsed = time.perf_counter() - t0
            vec.close()
            return n * steps / elapsed

        def python_rate():
            sims = [armlab.Simulation(SCENE, plant=plant, set=sets) for _ in range(n)]
            for s in sims:
                s.reset()
            row = tau[0].copy()
            t0 = time.perf_counter()
            for _ in range(steps):
                for s in sims:
                    s.step(row)
            return n * steps / (time.perf_counter() - t0)

        par, ser, pyl = [], [], []
        for _ in range(args.batches):
            par.append(rate(None))
            ser.append(rate(1))
            pyl.append(python_rate())
        ratios = [p / s for p, s in zip(par, ser)]
        print(f"  {plant:8s} pool {statistics.median(par):10.0f} / {max(par):10.0f}   "
              f"one thread {statistics.median(ser):10.0f} / {max(ser):10.0f}   "
              f"64 Python Simulations {statistics.median(pyl):10.0f}   "
              f"speed-up {statistics.median(ratios):.2f} (best {max(ratios):.2f}; "
              f"target 1.7 on 2 cores)")


CHILD = r"""
import resource, sys, numpy as np, armlab
steps, scene, path = int(sys.argv[1]), sys.argv[2], sys.argv[3]
with armlab.Simulation(scene, plant="analytic", set={"plant.duration": steps * 0.001},
                       csv=path) as sim:
    obs = sim.reset()
    tau = np.array([0.5, -0.25])
    while not obs.done:
        obs = sim.step(tau)
    sim.close()
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


def flat_memory(args):
    print("\n3. Peak RSS of a Simulation with csv= (analytic planar2, constant torque)")
    peaks = {}
    with tempfile.TemporaryDirectory() as tmp:
        for steps in (10_000, args.long_steps):
            path = os.path.join(tmp, f"{steps}.csv")
            t0 = time.perf_counter()
            out = subprocess.run([sys.executable, "-c", CHILD, str(steps), SCENE, path],
                                 check=True, capture_output=True, text=True)
            peaks[steps] = int(out.stdout.split()[-1])
            rows = sum(1 for _ in open(path)) - 1
            print(f"  {steps:>8d} steps: peak RSS {peaks[steps] / 1024:.1f} MiB, CSV "
                  f"{os.path.getsize(path) / 2**20:.1f} MiB ({rows} rows), "
                  f"{time.perf_counter() - t0:.1f} s")
    ratio = peaks[args.long_steps] / peaks[10_000]
    print(f"  ratio {ratio:.3f} (target <= 1.2)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--vector-steps", type=int, default=300)
    parser.add_argument("--batches", type=int, default=7)
    parser.add_argument("--long-steps", type=int, default=1_000_000)
    parser.add_argument("--skip", default="", help="comma list of 1,2,3 to skip")
    args = parser.parse_args()
    load = os.getloadavg()
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    print(f"armlab {armlab.__version__}; {cores} cores; load average {load[0]:.2f} "
          f"{load[1]:.2f} {load[2]:.2f}")
    skip = set(args.skip.split(","))
    if "1" not in skip:
        step_overhead(args)
    if "2" not in skip:
        vector_speed(args)
    if "3" not in skip:
        flat_memory(args)
    print(f"\nload average at the end {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
