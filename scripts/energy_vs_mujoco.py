#!/usr/bin/env python3
"""Free-motion energy error of armlab's rapier plant beside MuJoCo's on the same URDF and step.

    scripts/energy_vs_mujoco.py --bin PATH/TO/armlab [--json] [--only NAME]

For each shipped robot: released with zero torque from a state that moves (planar2: seed 000's
free fall from the horizontal), no contact, for the duration listed below at dt = 1 ms.

armlab's side is `armlab run --plant rapier --energy --json` on a scene written for the case:
its `energy.residual_max` and `energy.residual_final` (R = ΔT + ΔV − W_c − W_e + D, here
ΔT + ΔV + D since no torque and no contact act). MuJoCo's side loads the same URDF, contacts
disabled, its default semi-implicit Euler at the same dt, with mjENBL_ENERGY: after each mj_step
an mj_forward gives data.energy = (potential, kinetic) at the new state, and the residual is
E(t) − E(0) + D(t) with D the joint damping's loss Σ b q̇² dt summed with the step's end
velocity (MuJoCo integrates the damping implicitly). Both residuals are the engine's own energy
error: what the integrator put in (> 0) or took out.

Prints one line per robot, or with --json a list of objects (robot, dt, duration,
armlab_residual_max, armlab_residual_final, mujoco_residual_max, mujoco_residual_final,
energy_scale = max |T + V| of armlab's run, limit_reached: whether a joint came within 1e-3 of a
limit in MuJoCo's run, which the durations avoid). Exit 3 when mujoco cannot be imported (the caller
skips).
"""

import argparse
import json
import pathlib
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent

# name: (URDF, q0, qd0, duration s). States that move under gravity (or spin, for the SCARA,
# whose revolute joints are vertical), each duration ending before the first joint limit is
# reached (a limit's impact takes energy out in both engines, which is not integration error).
CASES = {
    "planar2": ("planar2.urdf", [0.0, 0.0], [0.0, 0.0], 2.0),
    "scara3": ("scara3.urdf", [0.0, 1.2, 0.1], [2.0, -3.0, 0.0], 0.2),
    "rpr3": ("rpr3.urdf", [0.0, 0.3, 1.5], [0.0, 0.0, 0.0], 0.2),
    "ur5": (
        "ur5.urdf",
        [0.0, -1.5707963267948966, 1.5707963267948966, -1.5707963267948966,
         -1.5707963267948966, 0.0],
        [0.0] * 6,
        0.6,
    ),
    "panda": (
        "panda.urdf",
        [0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398],
        [0.0] * 7,
        0.15,
    ),
}
DT = 1e-3


def armlab_residual(binary, urdf, q0, qd0, duration):
    """(residual_max, residual_final, total_max) of armlab's rapier run."""
    with tempfile.TemporaryDirectory() as tmp:
        scene = pathlib.Path(tmp) / "free.toml"
        scene.write_text(
            f'[robot]\nurdf = "{ROOT / "urdf" / urdf}"\nq0 = {q0}\nqd0 = {qd0}\n'
            f'[plant]\nkind = "rapier"\ndt = {DT}\nduration = {duration}\n'
            '[controller]\nkind = "none"\n'
        )
        out = subprocess.run([binary, "run", str(scene), "--energy", "--json"],
                             capture_output=True, text=True, check=True).stdout
    e = json.loads(out)["energy"]
    return e["residual_max"], e["residual_final"], e["total_max"]


def mujoco_residual(urdf, q0, qd0, duration):
    """(residual_max, residual_final, a joint limit reached) of MuJoCo's run."""
    import mujoco

    m = mujoco.MjModel.from_xml_path(str(ROOT / "urdf" / urdf))
    m.opt.timestep = DT
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    d = mujoco.MjData(m)
    d.qpos[:] = q0
    d.qvel[:] = qd0
    mujoco.mj_forward(m, d)
    e0 = d.energy[0] + d.energy[1]
    loss = 0.0
    worst = last = 0.0
    limit = False
    for _ in range(round(duration / DT)):
        mujoco.mj_step(m, d)
        mujoco.mj_forward(m, d)
        for j in range(m.njnt):
            low, high = m.jnt_range[j]
            limit |= bool(m.jnt_limited[j]) and not low + 1e-3 < d.qpos[j] < high - 1e-3
        loss += float(sum(b * v * v for b, v in zip(m.dof_damping, d.qvel))) * DT
        last = d.energy[0] + d.energy[1] - e0 + loss
        worst = max(worst, abs(last))
    return worst, last, limit


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--bin", required=True, help="the armlab binary")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--only", help="one robot of the list")
    args = parser.parse_args()
    try:
        import mujoco
    except ImportError:
        print("mujoco is not importable: skipped", file=sys.stderr)
        sys.exit(3)
    rows = []
    for name, (urdf, q0, qd0, duration) in CASES.items():
        if args.only and name != args.only:
            continue
        a_max, a_last, scale = armlab_residual(args.bin, urdf, q0, qd0, duration)
        m_max, m_last, limit = mujoco_residual(urdf, q0, qd0, duration)
        rows.append({
            "robot": name, "dt": DT, "duration": duration,
            "armlab_residual_max": a_max, "armlab_residual_final": a_last,
            "mujoco_residual_max": m_max, "mujoco_residual_final": m_last,
            "energy_scale": scale, "limit_reached": limit,
        })
    if args.json:
        print(json.dumps(rows, indent=1))
        return
    print(f"mujoco {mujoco.__version__}, dt = {DT * 1e3:g} ms, zero torque, no contact")
    print("robot duration_s rapier_max_J rapier_final_J mujoco_max_J mujoco_final_J max|T+V|_J")
    for r in rows:
        print(f"{r['robot']} {r['duration']:g} {r['armlab_residual_max']:.3e} "
              f"{r['armlab_residual_final']:.3e} {r['mujoco_residual_max']:.3e} "
              f"{r['mujoco_residual_final']:.3e} {r['energy_scale']:.3e}")


if __name__ == "__main__":
    main()
