#!/usr/bin/env python3
"""Times Pinocchio's C++ dynamics on armlab's URDFs and prints them beside armlab's criterion
numbers, with the ratios.

    scripts/dynamics_vs_pinocchio.py [--target DIR] [--reps N]

Run `cargo bench --bench dynamics` first (with the same CARGO_TARGET_DIR); armlab's times are read
from DIR/criterion/<bench>/new/estimates.json (the mean point estimate), DIR defaulting to
$CARGO_TARGET_DIR or ./target. Pinocchio (the `pin` package, e.g. the venv scripts/setup_venv.sh
builds) is timed from Python: each algorithm is called N times in a loop and the loop's time per
call is reported minus the per-call cost of the Python binding itself, measured the same way
with the same call on an empty model (`pin.Model()`, no joints: argument conversion and dispatch,
next to no C++ work). That overhead is printed: it is larger than the C++ times, so the Pinocchio
column is a difference of two noisy numbers and less certain than armlab's (a C++ harness would
need Eigen's headers, which the `pin` wheel does not ship). Pinocchio's algorithms: `rnea` (RNEA), `crba` (CRBA, upper triangle, as
armlab's fills M), and for the operational-space terms `computeMinverse` plus `computeFrameJacobian`
of the ee (the C++ work behind Λ = (J M⁻¹ Jᵀ)⁻¹; the small m×m products are left out because from
Python they would be numpy, not Pinocchio). armlab's `opspace_state` bench does CRBA, the task
Jacobian (with J̇q̇ and σ_min) and Λ, J̄, N: more work than Pinocchio's column, not less.
"""
import argparse
import json
import os
import pathlib
import sys
import time

try:
    import numpy as np
    import pinocchio as pin
except ImportError as e:
    sys.exit(f"needs numpy and pinocchio (pip package `pin`): {e}")

ROOT = pathlib.Path(__file__).resolve().parent.parent
ROBOTS = {
    "planar2": ([0.3, -0.7], [0.5, -1.0], [1.0, 2.0]),
    "scara3": ([0.3, -0.7, 0.2], [0.5, -1.0, 0.1], [1.0, 2.0, -0.5]),
    "ur5": ([0.3, -1.2, 1.4, -1.6, -1.5, 0.2], [0.5, -1.0, 0.1, 0.3, -0.2, 0.4],
            [1.0, 2.0, -0.5, 0.7, -1.1, 0.3]),
    "panda": ([0.1, -0.7, 0.2, -2.3, 0.1, 1.6, 0.7], [0.5, -1.0, 0.1, 0.3, -0.2, 0.4, 0.1],
              [1.0, 2.0, -0.5, 0.7, -1.1, 0.3, 0.2]),
}


def per_call(fn, reps):
    """Seconds per call of fn, best of 5 loops of `reps` calls."""
    best = float("inf")
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(reps):
            fn()
        best = min(best, (time.perf_counter() - t0) / reps)
    return best


def armlab_ns(target, bench):
    # criterion writes a benchmark id "a/b" to the folder "a_b".
    path = target / "criterion" / bench.replace("/", "_") / "new" / "estimates.json"
    try:
        return json.loads(path.read_text())["mean"]["point_estimate"]
    except (OSError, KeyError, ValueError):
        return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--target", default=os.environ.get("CARGO_TARGET_DIR", str(ROOT / "target")))
    ap.add_argument("--reps", type=int, default=100_000)
    args = ap.parse_args()
    target = pathlib.Path(args.target)
    print(f"pinocchio {pin.__version__}, numpy {np.__version__}, {args.reps} calls per loop")
    rows = []
    empty = pin.Model()
    empty_data = empty.createData()
    z = np.zeros(0)
    def empty_opspace():
        pin.computeMinverse(empty, empty_data, z)
        pin.computeFrameJacobian(empty, empty_data, z, 0, pin.LOCAL_WORLD_ALIGNED)
    overhead = {
        "rnea": per_call(lambda: pin.rnea(empty, empty_data, z, z, z), args.reps) * 1e9,
        "crba": per_call(lambda: pin.crba(empty, empty_data, z), args.reps) * 1e9,
        "opspace (pose)": per_call(empty_opspace, args.reps) * 1e9,
    }
    print("Python binding overhead per call (the same call on an empty model, subtracted): "
          + ", ".join(f"{k} {v:.0f} ns" for k, v in overhead.items()))
    for name, (q, qd, qdd) in ROBOTS.items():
        model = pin.buildModelFromUrdf(str(ROOT / "urdf" / f"{name}.urdf"))
        data = model.createData()
        q, qd, qdd = (np.array(v) for v in (q, qd, qdd))
        ee = model.getFrameId("ee") if model.existFrame("ee") else model.nframes - 1
        def opspace():
            pin.computeMinverse(model, data, q)
            pin.computeFrameJacobian(model, data, q, ee, pin.LOCAL_WORLD_ALIGNED)
        cases = [
            ("rnea", f"rnea/{name}", lambda: pin.rnea(model, data, q, qd, qdd)),
            ("crba", f"crba/{name}", lambda: pin.crba(model, data, q)),
        ]
        if name in ("ur5", "panda"):
            cases.append(("opspace (pose)", f"opspace_state/{name}_pose", opspace))
        for what, bench, fn in cases:
            pin_ns = max(per_call(fn, args.reps) * 1e9 - overhead[what], 0.0)
            ours = armlab_ns(target, bench)
            rows.append((name, what, ours, pin_ns))
    print(f"{'robot':8s} {'algorithm':15s} {'armlab ns':>10s} {'pinocchio ns':>13s} {'pinocchio/armlab':>17s}")
    for name, what, ours, theirs in rows:
        ratio = f"{theirs / ours:.2f}" if ours else "n/a"
        ours_s = f"{ours:.0f}" if ours else "(no bench)"
        print(f"{name:8s} {what:15s} {ours_s:>10s} {theirs:13.0f} {ratio:>17s}")


if __name__ == "__main__":
    main()
