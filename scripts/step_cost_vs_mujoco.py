#!/usr/bin/env python3
"""Per-step cost of armlab's rapier plant against MuJoCo's mj_step on the same URDF, in one run.

    scripts/step_cost_vs_mujoco.py [--profile release|dev] [--panda URDF] [--steps N]

Installs the Python peers first if the venv lacks them (scripts/setup_venv.sh: $ARMLAB_VENV,
default ~/.cache/armlab-venv) and re-runs itself with that venv's Python. armlab's side is
`cargo run --example step_cost` (CARGO_TARGET_DIR is honoured; use --profile release for numbers:
the dev profile runs armlab's own code at opt-level 1); MuJoCo's side is `mj_step` with the Euler
integrator at dt = 1 ms, timed over N steps in C (`mujoco.mj_step(m, d, nstep=N)`), the median
of 7 batches, like step_cost. Both sides time CPU time of their thread (step_cost:
CLOCK_THREAD_CPUTIME_ID; here time.thread_time), so that a shared machine's waiting for a core
is not counted; the ratio is still best measured on a quiet machine.

Cases (issue 11):
  planar2 free fall: τ = 0 from q = 0; MuJoCo with contacts disabled (armlab's links never touch
    each other and, with no world objects, carry no colliders).
  Panda joint PD hold (K_P = 100, K_D = 10 per joint, about q = 0): the example-robot-data Panda
    or --panda URDF; MuJoCo does the PD as joint stiffness and damping inside mj_step, once with
    its default collisions among the STL meshes and once with contacts disabled.
Then item 4: the planar2 free-fall error over 1 s against armlab's analytic plant
(examples/free_fall_accuracy.rs, which also prints rapier's rows) for MuJoCo at dt = 1, 0.5,
0.1 ms with its cost per simulated millisecond.
"""

import argparse
import os
import pathlib
import re
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
VENV = pathlib.Path(os.environ.get("ARMLAB_VENV", pathlib.Path.home() / ".cache/armlab-venv"))
BATCHES = 7


def ensure_venv():
    python = VENV / "bin/python"
    try:
        import mujoco  # noqa: F401

        return
    except ImportError:
        pass
    if not python.exists() or subprocess.run(
        [str(python), "-c", "import mujoco, example_robot_data"], capture_output=True
    ).returncode:
        subprocess.run(["bash", str(ROOT / "scripts/setup_venv.sh")], check=True)
    os.execv(str(python), [str(python), *sys.argv])


def robots_dir():
    for lib in (VENV / "lib").glob("python*"):
        d = lib / "site-packages/cmeel.prefix/share/example-robot-data/robots"
        if d.is_dir():
            return d
    return None


def armlab(profile, example, *args):
    cmd = ["cargo", "run", "--quiet", "--example", example]
    if profile == "release":
        cmd.insert(2, "--release")
    out = subprocess.run(cmd + ["--", *map(str, args)], cwd=ROOT, check=True,
                         capture_output=True, text=True).stdout
    return out


def armlab_us(profile, *args):
    out = armlab(profile, "step_cost", *args)
    return float(re.search(r"us_per_step ([0-9.]+)", out).group(1)), out.strip()


def load_mujoco(urdf):
    """MuJoCo cannot resolve package:// URIs: point them at the example-robot-data folder."""
    import mujoco

    text = pathlib.Path(urdf).read_text()
    if "package://" in text and robots_dir() is not None:
        text = text.replace("package://example-robot-data/robots/", f"{robots_dir()}/")
        with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False,
                                         dir=pathlib.Path(urdf).parent) as f:
            f.write(text)
            path = f.name
        try:
            return mujoco.MjModel.from_xml_path(path)
        finally:
            os.unlink(path)
    return mujoco.MjModel.from_xml_path(str(urdf))


def mujoco_us(model, steps):
    import mujoco

    data = mujoco.MjData(model)
    mujoco.mj_step(model, data, nstep=steps // 4)
    times = []
    for _ in range(BATCHES):
        t0 = time.thread_time()
        mujoco.mj_step(model, data, nstep=steps)
        times.append((time.thread_time() - t0) / steps * 1e6)
    return statistics.median(times)


def euler(model, dt):
    import mujoco

    model.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    model.opt.timestep = dt
    return model


def no_contacts(model):
    import mujoco

    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    return model


def pd_hold(model):
    model.jnt_stiffness[:] = 100.0
    model.qpos_spring[:] = 0.0
    model.dof_damping[:] += 10.0
    return model


def free_fall_error(model, reference, dt):
    import mujoco

    data = mujoco.MjData(model)
    every = round(dt / 1e-4)
    steps = round(1.0 / dt)
    worst = last = 0.0
    for k in range(1, steps + 1):
        mujoco.mj_step(model, data)
        r = reference[k * every]
        # planar2's joints turn about −y: MuJoCo's qpos is armlab's angle with the same sign
        # (both read the URDF axis).
        last = max(abs(data.qpos[0] - r[0]), abs(data.qpos[1] - r[1]))
        worst = max(worst, last)
    return worst, last, mujoco_us(model, 2000)


def main():
    ensure_venv()
    import mujoco

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--profile", choices=["release", "dev"], default="release")
    parser.add_argument("--panda", help="a Panda URDF (default: example-robot-data's)")
    parser.add_argument("--steps", type=int, default=20000)
    args = parser.parse_args()
    print(f"mujoco {mujoco.__version__}; armlab examples in the {args.profile} profile; "
          f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")

    planar2 = ROOT / "urdf/planar2.urdf"
    a, line = armlab_us(args.profile, "free", planar2, args.steps)
    m = mujoco_us(no_contacts(euler(load_mujoco(planar2), 1e-3)), args.steps)
    print(f"planar2 free fall: armlab rapier {a:.3f} µs/step, MuJoCo mj_step {m:.3f} µs/step, "
          f"ratio {a / m:.2f}  [{line}]")

    a, line = armlab_us(args.profile, "scara3_wall", args.steps)
    print(f"scara3 pressing the rigid wall: armlab rapier {a:.3f} µs/step  [{line}]")

    panda = args.panda
    if panda is None and robots_dir() is not None:
        panda = robots_dir() / "panda_description/urdf/panda.urdf"
    if panda is not None and pathlib.Path(panda).exists():
        a, line = armlab_us(args.profile, "hold", panda, max(args.steps // 10, 1000))
        mc = mujoco_us(pd_hold(euler(load_mujoco(panda), 1e-3)), args.steps // 4)
        mn = mujoco_us(no_contacts(pd_hold(euler(load_mujoco(panda), 1e-3))), args.steps // 4)
        print(f"Panda PD hold ({panda}): armlab rapier {a:.3f} µs/step; MuJoCo mj_step "
              f"{mc:.3f} µs/step with its mesh collisions (ratio {a / mc:.2f}), {mn:.3f} µs/step "
              f"without contacts (ratio {a / mn:.2f})  [{line}]")
    else:
        print("Panda: skipped (example-robot-data not found; pass --panda URDF)")

    with tempfile.TemporaryDirectory() as tmp:
        ref_path = pathlib.Path(tmp) / "reference.csv"
        rapier_rows = armlab(args.profile, "free_fall_accuracy", "--reference", ref_path)
        reference = [tuple(map(float, l.split(",")[1:])) for l in
                     ref_path.read_text().splitlines()[1:]]
    print("\nplanar2 free fall, 1 s, against armlab's analytic plant (rapier; µs from one run, "
          "the table above is the timing to quote):")
    print(rapier_rows.strip())
    print("MuJoCo Euler:")
    print("dt_ms max_error_rad final_error_rad us_per_step us_per_sim_ms")
    for dt in [1e-3, 5e-4, 1e-4]:
        worst, last, us = free_fall_error(no_contacts(euler(load_mujoco(planar2), dt)),
                                          reference, dt)
        print(f"{dt * 1e3:.1f} {worst:.3e} {last:.3e} {us:.3f} {us * 1e-3 / dt:.3f}")


if __name__ == "__main__":
    main()
