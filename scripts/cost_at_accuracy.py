#!/usr/bin/env python3
"""Cost per simulated second at equal accuracy: armlab's plants beside MuJoCo and Drake, one run.

    python3 scripts/cost_at_accuracy.py            # the whole benchmark, a few minutes on 2 cores

writes docs/cost_at_accuracy.png and the tables (with the run's date and load, and every point
measured) into docs/contact.md between its two `cost_at_accuracy.py` marker lines, and prints
them. Options: --budget S (the most thread CPU time one converged
reference may take, default 8 s; the sweeps stop before a finer point would exceed it), --cases,
--engines (comma lists, to run a part), --out DIR (write the PNG and the tables as
cost_at_accuracy.md there, docs/ untouched), --quick (budget 0.5 s, for a smoke test). The peers live in their own venv, $ARMLAB_BENCH_VENV (default
~/.cache/armlab-bench-venv), made from scripts/requirements-bench.txt on the first run (Drake's
wheel is large; the test venv does not get it); the script re-runs itself with that venv's Python.
armlab's side is `cargo build --release --example plant_cost` (CARGO_TARGET_DIR is honoured), whose
binary the script then calls once per setting.

Cases, each over 1 s from rest, contacts and joint limits off in every engine:
  planar2_free  urdf/planar2.urdf from q = 0 with τ = 0 (seed 000's free fall);
  panda_hold    urdf/panda.urdf from its ready pose under a joint PD hold of that pose, K_P = 100
                N m/rad and K_D = 10 N m s/rad on every joint;
  ur5_free      urdf/ur5.urdf from q = 0 with τ = 0 (the falling arm whips its wrist to 90 rad/s).
Engines and their accuracy knob, swept from coarse to fine:
  armlab analytic       Dormand–Prince rtol 1e-3 … (atol = rtol / 100), control period 1 ms;
  armlab rapier         substeps 1, 2, 4, … at dt = 1 ms;
  MuJoCo Euler, implicitfast, RK4   timestep 1 ms, 1/2, 1/4, … ;
  Drake discrete        MultibodyPlant time_step 1 ms, 1/2, 1/4, … ;
  Drake continuous      MultibodyPlant time_step 0 with its default error-controlled integrator
                        (runge_kutta3), target accuracy 1e-2, 1e-3, … .
The PD hold: armlab computes it from the plant's state once per 1 ms control period and holds it
(its control loop); MuJoCo has it as joint stiffness (qpos_spring = the pose) and damping, Drake as
a RevoluteSpring per joint and joint damping, both evaluated by the integrator itself. Each engine
is scored against its own converged run, so each measures its own integration error.

Accuracy: the largest joint error over the 1 s, sampled every 1 ms, against a converged reference
of the same engine: the same engine at a 16× smaller step than the finest swept (substeps × 16 for
rapier), or for the error-controlled integrators at a fixed tight tolerance (armlab rtol 1e-13 and
atol 1e-15, Drake accuracy 1e-9): at loose tolerances they take one step per 1 ms sample, where
two tolerances give the same run. Cost: thread CPU time (time.thread_time; armlab's
CLOCK_THREAD_CPUTIME_ID) of stepping 1 simulated second, the least of repeated runs (at least 0.3 s
of CPU in all, at most 9), so that a shared machine's waiting for a core is not counted and its
contention (caches, the sibling thread) as little as can be. Cost at a level: log-log
interpolation between the cheapest setting that reaches the level and the next cheaper one; "≤"
when the coarsest setting (1 ms) already reaches it, "≈ … (extrap.)" when the budget stopped the
sweep first (then extrapolated from the last two points, if the level is at most 100× below the
finest point's error), "> …" farther than that (the finest point's cost, a lower bound). Drake and
the armlab analytic plant land on every 1 ms sample (Drake's logger, armlab's control period),
MuJoCo and rapier step in multiples of it.
"""

import argparse
import datetime
import json
import math
import os
import pathlib
import re
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
VENV = pathlib.Path(os.environ.get("ARMLAB_BENCH_VENV",
                                   pathlib.Path.home() / ".cache/armlab-bench-venv"))
LEVELS = [1e-3, 1e-5]
# The farthest a cost is extrapolated: a level at most this factor below the finest point's error.
EXTRAPOLATE = 100.0
DURATION = 1.0
SAMPLE = 1e-3
MIN_CPU = 0.3
MAX_RUNS = 9
PANDA_READY = [0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398]
KP, KD = 100.0, 10.0
CASES = {
    "planar2_free": ("planar2", None),
    "panda_hold": ("panda", PANDA_READY),
    "ur5_free": ("ur5", None),
}
# The generated part of docs/contact.md lies between these lines.
BEGIN = "<!-- cost_at_accuracy.py: begin -->"
END = "<!-- cost_at_accuracy.py: end -->"
ENGINES = ["armlab analytic", "armlab rapier", "MuJoCo Euler", "MuJoCo implicitfast", "MuJoCo RK4",
           "Drake discrete", "Drake continuous"]


def ensure_venv():
    try:
        import matplotlib  # noqa: F401
        import mujoco  # noqa: F401
        import pydrake  # noqa: F401

        return
    except ImportError:
        pass
    python = VENV / "bin/python"
    if pathlib.Path(sys.prefix).resolve() == VENV.resolve():
        sys.exit(f"{python} lacks a peer: pip install -r scripts/requirements-bench.txt")
    if not python.exists():
        subprocess.run([sys.executable, "-m", "venv", str(VENV)], check=True)
    subprocess.run([str(python), "-m", "pip", "install", "-q", "--disable-pip-version-check", "-r",
                    str(ROOT / "scripts/requirements-bench.txt")], check=True)
    os.execv(str(python), [str(python), *sys.argv])


def urdf_text(robot):
    """The URDF without geometry (no engine here has contacts) and with every revolute joint
    unlimited (armlab's analytic plant has no limits; none is reached in these runs anyway)."""
    text = (ROOT / f"urdf/{robot}.urdf").read_text()
    text = re.sub(r"<collision>.*?</collision>|<visual>.*?</visual>", "", text, flags=re.S)
    return text.replace('type="revolute"', 'type="continuous"')


def timed(run_once):
    """The least thread CPU time of repeated `run_once()` (which returns its own CPU time): on a
    shared machine the other jobs only ever add to a run's time (caches, the sibling thread)."""
    times = []
    while len(times) < MAX_RUNS and (not times or sum(times) < MIN_CPU):
        times.append(run_once())
    return min(times), len(times)


# ---- armlab ---------------------------------------------------------------------------------

def armlab_binary():
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    subprocess.run(["cargo", "build", "--quiet", "--release", "--example", "plant_cost"], cwd=ROOT,
                   check=True)
    return target / "release/examples/plant_cost"


def armlab_run(binary, case, plant, keys, reference=False):
    args = [str(binary), case, plant, *[f"{k}={v}" for k, v in keys.items()]]
    if reference:
        args.append("min_cpu=1e-9")
    out = json.loads(subprocess.run(args, check=True, capture_output=True, text=True).stdout)
    return out["cpu_per_sim_s"], out["q"], out


# ---- MuJoCo ---------------------------------------------------------------------------------

def mujoco_model(case, integrator, h):
    import mujoco

    robot, hold = CASES[case]
    m = mujoco.MjModel.from_xml_string(urdf_text(robot))
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_LIMIT
    m.opt.integrator = getattr(mujoco.mjtIntegrator, integrator)
    m.opt.timestep = h
    if hold is not None:
        m.jnt_stiffness[:] = KP
        m.qpos_spring[:] = hold
        m.dof_damping[:] += KD
    return m


def mujoco_run(case, integrator, h, reference=False):
    import mujoco

    m = mujoco_model(case, integrator, h)
    q0 = CASES[case][1] or [0.0] * m.nq
    per_sample = round(SAMPLE / h)
    steps = per_sample * round(DURATION / SAMPLE)

    def fresh():
        d = mujoco.MjData(m)
        d.qpos[:] = q0
        return d

    d = fresh()
    q = [d.qpos.tolist()]
    for _ in range(round(DURATION / SAMPLE)):
        mujoco.mj_step(m, d, nstep=per_sample)
        q.append(d.qpos.tolist())
    if reference:
        return math.nan, q

    def once():
        d = fresh()
        t0 = time.thread_time()
        mujoco.mj_step(m, d, nstep=steps)
        return time.thread_time() - t0

    return timed(once)[0] / DURATION, q


# ---- Drake ----------------------------------------------------------------------------------

def drake_simulator(case, h, accuracy):
    from pydrake.all import (AddMultibodyPlantSceneGraph, BodyIndex, DiagramBuilder,
                             LogVectorOutput, Parser, ResetIntegratorFromFlags, RevoluteSpring,
                             Simulator)

    robot, hold = CASES[case]
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, h)
    Parser(plant).AddModelsFromString(urdf_text(robot), "urdf")
    # The URDF's root link is armlab's fixed base: weld it (Drake would make it free).
    children = {plant.get_joint(j).child_body().index() for j in plant.GetJointIndices()}
    roots = [BodyIndex(i) for i in range(1, plant.num_bodies()) if BodyIndex(i) not in children]
    plant.WeldFrames(plant.world_frame(), plant.get_body(roots[0]).body_frame())
    joints = [plant.get_joint(j) for j in plant.GetJointIndices()
              if plant.get_joint(j).num_velocities() == 1]
    if hold is not None:
        for joint, q in zip(joints, hold):
            plant.AddForceElement(RevoluteSpring(joint, q, KP))
            joint.set_default_damping(joint.default_damping() + KD)
    plant.Finalize()
    log = LogVectorOutput(plant.get_state_output_port(), builder, SAMPLE)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    for joint, q in zip(joints, hold or [0.0] * len(joints)):
        joint.set_angle(context, q)
    if h == 0.0:
        ResetIntegratorFromFlags(simulator, "runge_kutta3", SAMPLE)
        simulator.get_mutable_integrator().set_target_accuracy(accuracy)
    simulator.Initialize()
    return simulator, log, plant.num_positions()


def drake_run(case, h, accuracy, reference=False):
    def once(keep=None):
        simulator, log, nq = drake_simulator(case, h, accuracy)
        t0 = time.thread_time()
        simulator.AdvanceTo(DURATION)
        seconds = time.thread_time() - t0
        if keep is not None:
            data = log.FindLog(simulator.get_context()).data()
            keep.extend(data[:nq, k].tolist() for k in range(data.shape[1]))
        return seconds

    q = []
    first = once(q)
    if reference:
        return math.nan, q
    if first >= MIN_CPU:
        return first / DURATION, q
    return timed(once)[0] / DURATION, q


# ---- sweeps ---------------------------------------------------------------------------------

def max_diff(a, b):
    return max(abs(x - y) for ra, rb in zip(a, b) for x, y in zip(ra, rb))


def engine_plan(engine, binary):
    """(kind, settings coarse to fine, run(case, setting) → (cpu, q), reference(case, finest) → q).

    Step methods are scored against the same engine at a 16× smaller step than the finest swept;
    the error-controlled integrators against a fixed tight tolerance (at a loose one they take
    one step per 1 ms sample, so tolerances apart give bit-identical runs and say nothing)."""
    steps = [SAMPLE / 2**k for k in range(0, 16)]
    if engine == "armlab analytic":
        def run(case, rtol, reference=False):
            cpu, q, _ = armlab_run(binary, case, "analytic", {"rtol": rtol, "atol": rtol / 100},
                                   reference)
            return cpu, q
        return ("tol", [10.0**-k for k in range(3, 12)], run,
                lambda case, _: run(case, 1e-13, True)[1])
    if engine == "armlab rapier":
        def run(case, substeps, reference=False):
            cpu, q, _ = armlab_run(binary, case, "rapier", {"substeps": substeps}, reference)
            return cpu, q
        return ("step", [2**k for k in range(0, 14)], run,
                lambda case, s: run(case, s * 16, True)[1])
    if engine.startswith("MuJoCo"):
        integrator = {"MuJoCo Euler": "mjINT_EULER", "MuJoCo implicitfast": "mjINT_IMPLICITFAST",
                      "MuJoCo RK4": "mjINT_RK4"}[engine]
        return ("step", steps, lambda case, h: mujoco_run(case, integrator, h),
                lambda case, h: mujoco_run(case, integrator, h / 16, True)[1])
    if engine == "Drake discrete":
        return ("step", steps, lambda case, h: drake_run(case, h, None),
                lambda case, h: drake_run(case, h / 16, None, True)[1])
    if engine == "Drake continuous":
        return ("tol", [10.0**-k for k in range(2, 11)], lambda case, a: drake_run(case, 0.0, a),
                lambda case, _: drake_run(case, 0.0, 1e-9, True)[1])
    raise ValueError(engine)


def sweep(engine, case, binary, budget):
    """The engine's points (setting, cpu per simulated s, error) from coarse to fine: step
    methods until the last two differ by less than 0.3 of the finest level, error-controlled ones
    (at least three points) until the error is 0.05 of it; both stop earlier when the next point (and, for step methods,
    its reference, 16× its cost) would exceed the budget."""
    kind, settings, run, reference = engine_plan(engine, binary)
    ref = reference(case, None) if kind == "tol" else None
    points = []
    stopped_by_budget = False
    for s in settings:
        cpu, q = run(case, s)
        points.append({"setting": s, "cpu": cpu, "q": q})
        if kind == "tol":
            if len(points) >= 3 and max_diff(q[1:], ref[1:]) < 0.05 * LEVELS[-1]:
                break
        elif len(points) >= 2 and max_diff(q, points[-2]["q"]) < 0.3 * LEVELS[-1]:
            break
        growth = cpu / points[-2]["cpu"] if len(points) >= 2 else 2.0
        if cpu * max(growth, 1.0) * (16.0 if kind == "step" else 1.0) > budget:
            stopped_by_budget = True
            break
    if ref is None:
        ref = reference(case, points[-1]["setting"])
    for p in points:
        p["error"] = max_diff(p["q"][1:], ref[1:])
        del p["q"]
    return {"engine": engine, "case": case, "points": points, "budget_stop": stopped_by_budget}


def cost_at(points, level):
    """(cost, how): how is '' (interpolated), '≤' (the coarsest point reaches the level),
    'extrap.' (extrapolated from the last two points, at most EXTRAPOLATE in error below the
    finest) or '>' (farther than that: the finest point's cost is a lower bound)."""
    reached = [i for i, p in enumerate(points) if p["error"] <= level]
    if not reached:
        b = points[-1]
        a = points[-2] if len(points) >= 2 else None
        if a is None or b["error"] >= a["error"] or b["error"] > EXTRAPOLATE * level:
            return b["cpu"], ">"
        slope = math.log(b["cpu"] / a["cpu"]) / math.log(b["error"] / a["error"])
        return b["cpu"] * (level / b["error"]) ** slope, "extrap."
    i = min(reached, key=lambda j: points[j]["cpu"])
    if 0 in reached:
        # The coarsest point reaches it already; any cheaper one reaching it is as good.
        return points[i]["cpu"], "≤"
    a, b = points[i - 1], points[i]
    if a["error"] <= level or a["cpu"] >= b["cpu"] or a["error"] <= b["error"]:
        return b["cpu"], ""
    slope = math.log(b["cpu"] / a["cpu"]) / math.log(b["error"] / a["error"])
    return a["cpu"] * (level / a["error"]) ** slope, ""


def fmt_ms(seconds):
    ms = seconds * 1e3
    return f"{ms:.3g}" if ms < 1000 else f"{ms:.0f}"


def setting_label(engine, s):
    if engine == "armlab analytic":
        return f"rtol {s:.0e}"
    if engine == "armlab rapier":
        return f"{s} substeps"
    if engine == "Drake continuous":
        return f"accuracy {s:.0e}"
    return f"h = {s * 1e3:.4g} ms"


def setting_for(points, level, engine):
    reached = [p for p in points if p["error"] <= level]
    if not reached:
        return f"beyond {setting_label(engine, points[-1]['setting'])}"
    return setting_label(engine, min(reached, key=lambda p: p["cpu"])["setting"])


def per_step_table(binary, cases):
    """Item 4: the analytic plant per 1 ms step at the default tolerances beside MuJoCo's RK4."""
    rows = []
    for case in cases:
        _, q, out = armlab_run(binary, case, "analytic", {})
        _, q_ref, _ = armlab_run(binary, case, "analytic", {"rtol": 1e-13, "atol": 1e-15}, True)
        cpu, q_mj = mujoco_run(case, "mjINT_RK4", 1e-3)
        q_mj_ref = mujoco_run(case, "mjINT_RK4", 1e-3 / 16, True)[1]
        rows.append({
            "case": case, "armlab_us": out["us_per_step"], "rhs": out["rhs"],
            "accepted": out["accepted"], "rejected": out["rejected"],
            "armlab_error": max_diff(q[1:], q_ref[1:]), "mujoco_us": cpu * 1e6 * SAMPLE,
            "mujoco_error": max_diff(q_mj[1:], q_mj_ref[1:]),
        })
    return rows


def plot(results, cases, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(cases), figsize=(6.2 * len(cases), 4.8), squeeze=False)
    markers = dict(zip(ENGINES, "os^vD<>"))
    for ax, case in zip(axes[0], cases):
        for r in results:
            if r["case"] != case:
                continue
            pts = [p for p in r["points"] if p["error"] > 0]
            ax.loglog([p["error"] for p in pts], [p["cpu"] * 1e3 for p in pts],
                      marker=markers.get(r["engine"], "o"), label=r["engine"])
        for level in LEVELS:
            ax.axvline(level, color="grey", lw=0.8, ls="--")
        ax.set_title(case.replace("_", " "))
        ax.set_xlabel("largest joint error over 1 s against the engine's converged run (rad)")
        ax.set_ylabel("thread CPU ms per simulated second")
        ax.invert_xaxis()
        ax.grid(True, which="both", lw=0.3)
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    ensure_venv()
    import mujoco
    import pydrake

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--budget", type=float, default=8.0)
    parser.add_argument("--cases", default="planar2_free,panda_hold,ur5_free")
    parser.add_argument("--engines", default=",".join(ENGINES))
    parser.add_argument("--out", help="write cost_at_accuracy.png and .md here instead of docs/")
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    budget = 0.5 if args.quick else args.budget
    cases = args.cases.split(",")
    engines = args.engines.split(",")
    started = time.time()
    load_before = os.getloadavg()
    drake_version = subprocess.run([sys.executable, "-m", "pip", "show", "drake"],
                                   capture_output=True, text=True).stdout
    drake_version = re.search(r"Version: (\S+)", drake_version)
    drake_version = drake_version.group(1) if drake_version else pydrake.__file__
    binary = armlab_binary()

    results = []
    for case in cases:
        for engine in engines:
            t0 = time.time()
            r = sweep(engine, case, binary, budget)
            results.append(r)
            print(f"{case} {engine}: " + ", ".join(
                f"{setting_label(engine, p['setting'])}: {p['error']:.2e} rad "
                f"{fmt_ms(p['cpu'])} ms" for p in r["points"])
                + f"  [{time.time() - t0:.1f} s]", flush=True)
    per_step = per_step_table(binary, ["ur5_free", "panda_hold"])
    load_after = os.getloadavg()
    uptime = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()

    date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        f"Run of `scripts/cost_at_accuracy.py` on {date}: {os.cpu_count()} cores, load average "
        f"{load_before[0]:.2f} at the start and {load_after[0]:.2f} at the end (`uptime`: "
        f"{uptime}); {time.time() - started:.0f} s in all. MuJoCo {mujoco.__version__}, Drake "
        f"{drake_version}, armlab release profile. Reference budget {budget:g} s.",
        "",
        "Thread CPU ms per simulated second at the largest joint error over 1 s (the setting "
        "that reaches it):",
        "",
        "| engine | " + " | ".join(f"{c.replace('_', ' ')} ≤ {lv:.0e} rad" for c in cases
                                   for lv in LEVELS) + " |",
        "| --- |" + " --- |" * (len(cases) * len(LEVELS)),
    ]
    for engine in engines:
        cells = []
        for case in cases:
            r = next(x for x in results if x["engine"] == engine and x["case"] == case)
            for level in LEVELS:
                cost, how = cost_at(r["points"], level)
                prefix = {"≤": "≤ ", "extrap.": "≈ ", ">": "> "}.get(how, "")
                suffix = " (extrap.)" if how == "extrap." else ""
                cells.append(f"{prefix}{fmt_ms(cost)}{suffix} ({setting_for(r['points'], level, engine)})")
        lines.append(f"| {engine} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "Per 1 ms step at armlab's default tolerances (rtol 1e-10, atol 1e-12) beside MuJoCo's "
        "`mj_step` with mjINT_RK4 at dt = 1 ms (µs of thread CPU time; errors against each "
        "engine's converged run as above):",
        "",
        "| case | armlab analytic µs/step | RHS evaluations / step (accepted, rejected DP steps) | "
        "its error (rad) | MuJoCo RK4 µs/step | its error (rad) | armlab / MuJoCo |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in per_step:
        lines.append(
            f"| {r['case'].replace('_', ' ')} | {r['armlab_us']:.2f} | {r['rhs']:.2f} "
            f"({r['accepted']:.2f}, {r['rejected']:.3f}) | {r['armlab_error']:.1e} | "
            f"{r['mujoco_us']:.2f} | {r['mujoco_error']:.1e} | "
            f"{r['armlab_us'] / r['mujoco_us']:.2f} |")
    table = "\n".join(lines) + "\n"
    print()
    print(table)
    raw = ["<details><summary>Every point of the run (setting: error rad, CPU ms per simulated "
           "s)</summary>", ""]
    for r in results:
        raw.append(f"- {r['case']}, {r['engine']}: " + "; ".join(
            f"{setting_label(r['engine'], p['setting'])}: {p['error']:.2e}, {fmt_ms(p['cpu'])}"
            for p in r["points"]))
    raw += ["", "</details>"]
    block = table + "\n" + "\n".join(raw) + "\n"
    if args.out:
        out = pathlib.Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "cost_at_accuracy.md").write_text(block)
        png = out / "cost_at_accuracy.png"
        written = [png, out / "cost_at_accuracy.md"]
    else:
        png = ROOT / "docs/cost_at_accuracy.png"
        doc = ROOT / "docs/contact.md"
        text = doc.read_text()
        begin, end = text.index(BEGIN) + len(BEGIN), text.index(END)
        doc.write_text(text[:begin] + "\n" + block + text[end:])
        written = [png, doc]
    plot(results, cases, png)
    print("wrote " + " and ".join(map(str, written)))

if __name__ == "__main__":
    main()
