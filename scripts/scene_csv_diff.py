#!/usr/bin/env python3
"""Run every shipped scene through an armlab binary, and compare two such captures.

Used to check that a refactor keeps behaviour: capture with the binary before the change (on the
scenes as they were), capture again after, then compare.

    scripts/scene_csv_diff.py capture --bin OLD/armlab --scenes OLD/scenes --out before/
    scripts/scene_csv_diff.py capture --bin target/debug/armlab --scenes scenes --out after/
    scripts/scene_csv_diff.py compare before/ after/ [--rtol 1e-9]

`capture` runs each scene on the rapier plant and, where the analytic plant can run it, on the
analytic plant, writing `<scene>.<plant>.csv` and the `--json` summary as `<scene>.<plant>.json`
(compare those with diff). `compare` says, per file, whether it is
byte-identical, agrees to `rtol`, or differs (then the worst column with its deviation). A file
whose header only gains columns after the existing ones (the free bodies' `obj<k>_*` poses) is
"identical +N cols" when every existing column is byte-identical, else its existing columns are
compared as any other file's. A value's
deviation is |a - b| / s, where s is the column's largest magnitude (at least 1e-300), so a column
of zeros and round-off is judged on the column's scale, not on each entry. NaN equals NaN.
Exit code: 0 when every analytic file agrees to rtol, 1 otherwise (rapier files are listed and
left to the reader: the engine's output may change for reasons the report must explain).
Python's standard library only.
"""
import argparse
import csv
import math
import pathlib
import subprocess
import sys


def capture(args):
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    scenes = sorted(pathlib.Path(args.scenes).glob("*.toml"))
    for scene in scenes:
        for plant in ("rapier", "analytic"):
            csv_path = out / f"{scene.stem}.{plant}.csv"
            cmd = [args.bin, "run", str(scene), "--plant", plant, "--csv", str(csv_path), "--json"]
            r = subprocess.run(cmd, capture_output=True, text=True)
            if r.returncode == 0:
                (out / f"{scene.stem}.{plant}.json").write_text(r.stdout)
            status = "ok" if r.returncode == 0 else f"exit {r.returncode}: {r.stderr.strip()}"
            print(f"{scene.stem:40s} {plant:9s} {status}")


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(v) for v in row] for row in rows[1:]]


def same(a, b):
    return (math.isnan(a) and math.isnan(b)) or a == b


def read_text(path):
    with open(path, newline="") as f:
        return list(csv.reader(f))


def compare_file(a_path, b_path):
    if a_path.read_bytes() == b_path.read_bytes():
        return "identical", 0.0, ""
    ha, ra = read(a_path)
    hb, rb = read(b_path)
    if ha != hb and hb[: len(ha)] == ha:
        # Columns appended after every existing one: the existing ones must be byte-identical
        # (as text), else they are compared as numbers like any other file.
        added = hb[len(ha):]
        ta, tb = read_text(a_path), read_text(b_path)
        if len(ta) == len(tb) and all(x == y[: len(ha)] for x, y in zip(ta, tb)):
            return f"identical +{len(added)} cols", 0.0, f"added {added}"
        rb = [row[: len(ha)] for row in rb]
        hb = ha
    if ha != hb:
        return "header differs", math.inf, f"{ha} vs {hb}"
    if len(ra) != len(rb):
        return "row count differs", math.inf, f"{len(ra)} vs {len(rb)} rows"
    worst, where = 0.0, ""
    for j, name in enumerate(ha):
        scale = max([abs(r[j]) for r in ra if not math.isnan(r[j])] + [1e-300])
        for i, (x, y) in enumerate(zip(ra, rb)):
            if same(x[j], y[j]):
                continue
            if math.isnan(x[j]) or math.isnan(y[j]):
                return "NaN differs", math.inf, f"{name} row {i}"
            dev = abs(x[j] - y[j]) / scale
            if dev > worst:
                worst, where = dev, f"{name} row {i}: {x[j]!r} vs {y[j]!r}"
    return "differs", worst, where


def compare(args):
    a_dir, b_dir = pathlib.Path(args.before), pathlib.Path(args.after)
    names = sorted({p.name for p in a_dir.glob("*.csv")} | {p.name for p in b_dir.glob("*.csv")})
    failed = 0
    for name in names:
        a, b = a_dir / name, b_dir / name
        if not a.exists() or not b.exists():
            print(f"{name:50s} only in {'after' if b.exists() else 'before'}")
            failed += name.endswith(".analytic.csv")
            continue
        verdict, dev, where = compare_file(a, b)
        if verdict == "differs" and dev <= args.rtol:
            verdict = f"agrees to {args.rtol:g}"
        print(f"{name:50s} {verdict:22s} {dev:10.3e} {where}")
        if name.endswith(".analytic.csv") and not (verdict.startswith("identical") or verdict.startswith("agrees")):
            failed += 1
    print(f"{failed} analytic file(s) outside {args.rtol:g}")
    return 1 if failed else 0


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("capture")
    c.add_argument("--bin", required=True)
    c.add_argument("--scenes", required=True)
    c.add_argument("--out", required=True)
    d = sub.add_parser("compare")
    d.add_argument("before")
    d.add_argument("after")
    d.add_argument("--rtol", type=float, default=1e-9)
    args = p.parse_args()
    if args.cmd == "capture":
        capture(args)
        return 0
    return compare(args)


if __name__ == "__main__":
    sys.exit(main())
