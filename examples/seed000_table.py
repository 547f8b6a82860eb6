"""Seed 000's steady-state error table from Python: PD (inertia-weighted), computed torque and
the adaptive law, each with an internal model whose masses are x 1.1, 1.2, 1.3, holding
theta_d = (30 deg, -60 deg) on planar2 (scenes/planar2_hold.toml). It is the table of the report's
joint-control section (src/report/joint_control.rs), printed beside the seed's printed numbers
and drawn as a bar chart.

    python examples/seed000_table.py [--plant analytic|rapier] [--out seed000_table.png]

Needs the armlab package (pip install ./python) and matplotlib; run it from the repository root.
"""

import argparse
import math
from pathlib import Path

import armlab

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "scenes" / "planar2_hold.toml"
LAWS = [("inertia_pd", "PD"), ("computed_torque", "computed torque"), ("adaptive_mass", "adaptive")]
MASSES = [1.1, 1.2, 1.3]
# Seed 000's printed table (deg), [mass case][law], as the report quotes it.
SEED = {
    "joint1": [[0.4580, 0.0416, -0.0178], [0.4996, 0.0833, -0.0036], [0.5412, 0.1249, 0.0148]],
    "joint2": [[0.1236, 0.0112, -0.0085], [0.1349, 0.0225, -0.0018], [0.1461, 0.0337, 0.0057]],
}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plant", default="analytic", choices=["analytic", "rapier"])
    parser.add_argument("--out", default="seed000_table.png", help="the figure (PNG)")
    args = parser.parse_args()

    rows = armlab.sweep(
        SCENE,
        vary={
            "controller.model.mass_scale": MASSES,
            "controller.kind": [law for law, _ in LAWS],
        },
        plant=args.plant,
    )
    if rows.failures():
        raise SystemExit(f"{rows.failures()} run(s) failed: {[r['error'] for r in rows if r['error']]}")
    deg = 180.0 / math.pi
    # e_ss[joint][mass case][law], degrees; rows come first mass slowest, then law.
    e_ss = {
        joint: [[rows[m * len(LAWS) + l][f"steady_state_error.{joint}"] * deg for l in range(len(LAWS))]
                for m in range(len(MASSES))]
        for joint in SEED
    }

    for joint, table in e_ss.items():
        print(f"Steady-state error of {joint} (deg) on the {args.plant} plant, armlab | seed:")
        print(f"{'masses':>8} " + " ".join(f"{name:>24}" for _, name in LAWS))
        for m, mass in enumerate(MASSES):
            cells = [f"{table[m][l]:>11.4f} | {SEED[joint][m][l]:>10.4f}" for l in range(len(LAWS))]
            print(f"{'x ' + str(mass):>8} " + " ".join(f"{c:>24}" for c in cells))
        print()

    import matplotlib.pyplot as plt  # MPLBACKEND=Agg (as in CI) draws without a display

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    width = 0.8 / len(LAWS)
    for ax, (joint, table) in zip(axes, e_ss.items()):
        for l, (_, name) in enumerate(LAWS):
            xs = [m + (l - 1) * width for m in range(len(MASSES))]
            ax.bar(xs, [table[m][l] for m in range(len(MASSES))], width, label=f"{name} (armlab)")
            ax.scatter(xs, [SEED[joint][m][l] for m in range(len(MASSES))], color="k", marker="_",
                       s=200, zorder=3, label="seed 000" if l == 0 else None)
        ax.axhline(0.0, color="grey", linewidth=0.5)
        ax.set_xticks(range(len(MASSES)), [f"masses x {m}" for m in MASSES])
        ax.set_ylabel(f"steady-state error of {joint} (deg)")
        ax.set_title(f"{joint}, {args.plant} plant")
    axes[0].legend(fontsize=8, loc="upper right")
    fig.savefig(args.out, dpi=100)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
