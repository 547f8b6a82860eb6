#!/usr/bin/env python3
"""Times Pinocchio's C++ dynamics on armlab's URDFs and prints them beside armlab's criterion
numbers, with the ratios.

    scripts/dynamics_vs_pinocchio.py [--target DIR] [--reps N] [--python]

Run `cargo bench --bench dynamics` first (with the same CARGO_TARGET_DIR); armlab's times are read
from DIR/criterion/<bench>/new/estimates.json (the slope criterion prints, else the mean), DIR defaulting to
$CARGO_TARGET_DIR or ./target.

Pinocchio is timed in C++: scripts/pinocchio_bench.cpp is compiled (g++ -O3, no -march, as cargo
builds armlab; about 90 s on 2 cores, cached beside this script's build folder) against the headers
and libraries of the `pin` wheel, with Eigen's and urdfdom's headers from `cmeel-eigen` and
`cmeel-urdfdom-headers` (all three in python/requirements-test.txt, so the venv
scripts/setup_venv.sh builds has them). It times `rnea`, `crba` (upper triangle, as armlab's fills
M), the projection Λ = (J M⁻¹ Jᵀ)⁻¹, J̄, N from a given M and J by Cholesky (armlab's
`opspace/<robot>_pose`) and CRBA + forward kinematics at (q, q̇, 0) + the ee frame Jacobian + J̇q̇
(`getFrameClassicalAcceleration` at zero q̈) + that projection, like for like with armlab's
`opspace_state/<robot>_pose` (CRBA, the task update with J̇q̇ and the singularity-threshold test,
the projection; armlab alone tests σ_min(J) against the threshold) and
`aba` (forward dynamics, against both armlab's `aba/<robot>` and its CRBA + Cholesky
`forward/<robot>`), and on the UR5 and the Panda `computeRNEADerivatives` and
`computeABADerivatives` (against armlab's `rnea_derivatives/<robot>` and `fd_derivatives/<robot>`).

`--python` times Pinocchio from Python instead (when no compiler is at hand): each call minus the
binding's own cost on an empty model, a difference of two noisy numbers, and for the
operational-space terms `computeMinverse` plus `computeFrameJacobian` only.
"""
import argparse
import json
import os
import pathlib
import subprocess
import sys
import sysconfig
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
    # The slope (what criterion prints as "time:" for its linear sampling), else the mean.
    try:
        estimates = json.loads(path.read_text())
        return (estimates.get("slope") or estimates["mean"])["point_estimate"]
    except (OSError, KeyError, TypeError, ValueError):
        return None


def compile_harness(build):
    """Builds scripts/pinocchio_bench.cpp against the venv's Pinocchio; returns the binary."""
    prefix = pathlib.Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix"
    source = ROOT / "scripts" / "pinocchio_bench.cpp"
    binary = build / "pinocchio_bench"
    if binary.exists() and binary.stat().st_mtime > source.stat().st_mtime:
        return binary
    for header in ("eigen3/Eigen/Cholesky", "urdfdom_headers/urdf_model/model.h",
                   "pinocchio/algorithm/rnea.hpp"):
        if not (prefix / "include" / header).exists():
            sys.exit(f"missing {prefix / 'include' / header}: install python/requirements-test.txt "
                     "(scripts/setup_venv.sh), or use --python")
    build.mkdir(parents=True, exist_ok=True)
    # The definitions Pinocchio's CMake config exports (its joint variant has 25 types).
    defines = ["BOOST_MPL_LIMIT_LIST_SIZE=30", "BOOST_MPL_LIMIT_VECTOR_SIZE=30",
               "BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", "BOOST_FUSION_INVOKE_MAX_ARITY=12", "NDEBUG"]
    include = prefix / "include"
    cmd = (["g++", "-O3", "-std=c++17"] + [f"-D{d}" for d in defines]
           + [f"-I{include}", f"-I{include / 'eigen3'}", f"-I{include / 'urdfdom_headers'}",
              f"-I{include / 'urdfdom'}", str(source), "-o", str(binary), f"-L{prefix / 'lib'}",
              "-lpinocchio_parsers", "-lpinocchio_default", "-lurdfdom_model",
              f"-Wl,-rpath,{prefix / 'lib'}"])
    print("compiling scripts/pinocchio_bench.cpp against Pinocchio's headers (about 90 s) ...",
          flush=True)
    subprocess.run(cmd, check=True)
    return binary


def cpp_times(binary, name, q, qd, qdd, reps):
    """{case: ns} from the C++ harness for one robot."""
    values = [str(v) for v in list(q) + list(qd) + list(qdd)]
    out = subprocess.run([str(binary), str(ROOT / "urdf" / f"{name}.urdf"), "ee", str(reps)]
                         + values, check=True, capture_output=True, text=True).stdout
    return {k: float(v) for k, v in (line.split() for line in out.splitlines())}


def main_cpp(args, target):
    binary = compile_harness(target / "pinocchio_bench")
    print(f"pinocchio {pin.__version__} in C++ (scripts/pinocchio_bench.cpp), best of 5 loops of "
          f"{args.reps} calls")
    rows = []
    for name, (q, qd, qdd) in ROBOTS.items():
        times = cpp_times(binary, name, q, qd, qdd, args.reps)
        cases = [("rnea", f"rnea/{name}", "rnea"), ("crba", f"crba/{name}", "crba"),
                 ("aba", f"aba/{name}", "aba"), ("crba+chol fd", f"forward/{name}", "aba")]
        if name in ("ur5", "panda"):
            cases += [("∂RNEA", f"rnea_derivatives/{name}", "rnea_derivatives"),
                      ("∂FD (∂ABA)", f"fd_derivatives/{name}", "aba_derivatives"),
                      ("Λ, J̄, N (pose)", f"opspace/{name}_pose", "opspace_pose"),
                      ("state (pose)", f"opspace_state/{name}_pose", "opspace_state_pose")]
        for what, bench, key in cases:
            rows.append((name, what, armlab_ns(target, bench), times[key]))
    print_rows(rows)


def print_rows(rows):
    print(f"{'robot':8s} {'algorithm':15s} {'armlab ns':>10s} {'pinocchio ns':>13s} {'pinocchio/armlab':>17s}")
    for name, what, ours, theirs in rows:
        ratio = f"{theirs / ours:.2f}" if ours else "n/a"
        ours_s = f"{ours:.0f}" if ours else "(no bench)"
        print(f"{name:8s} {what:15s} {ours_s:>10s} {theirs:13.0f} {ratio:>17s}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--target", default=os.environ.get("CARGO_TARGET_DIR", str(ROOT / "target")))
    ap.add_argument("--reps", type=int, default=100_000)
    ap.add_argument("--python", action="store_true", help="time Pinocchio from Python instead")
    args = ap.parse_args()
    target = pathlib.Path(args.target)
    if not args.python:
        return main_cpp(args, target)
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
    print_rows(rows)


if __name__ == "__main__":
    main()
