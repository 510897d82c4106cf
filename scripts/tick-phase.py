#!/usr/bin/env python3
"""How a plan's MuJoCo landing depends on where its slide start T1 falls in a 2 ms control tick.

Plans the regrasp sampled at 20 kHz without the lead-in alignment (`slidegrasp plan --rate 20000
--no-align`), then executes it at the testbed's 500 Hz (`slidegrasp simulate`) after the rest
that puts T1 at each of the given fractions of a tick past a tick (0: T1 on a tick), and prints
the final-grasp error for each.

    python3 scripts/tick-phase.py [--init X,Y,DEG] [--goal X,Y,DEG] [--mu-true MU]
                                  [--phases 0,0.1,...,0.9]

The binary is this clone's `target/release/slidegrasp` (build it first).
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BINARY = os.path.join(ROOT, "target", "release", "slidegrasp")
TICK = 0.002


def run(args):
    out = subprocess.run([BINARY] + args, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"slidegrasp {' '.join(args)} failed: {out.stderr.strip()}")
    return json.loads(out.stdout)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--init", default="-0.011,-0.022,164")
    ap.add_argument("--goal", default="0,0,180")
    ap.add_argument("--mu-true", default="0.16")
    ap.add_argument("--phases", default=",".join(f"{k / 10:.1f}" for k in range(10)),
                    help="where T1 falls in its tick, comma-separated fractions in [0, 1)")
    a = ap.parse_args()
    try:
        phases = [float(x) for x in a.phases.split(",")]
    except ValueError:
        sys.exit(f"--phases {a.phases!r}: expected comma-separated numbers in [0, 1)")
    if not all(0.0 <= x < 1.0 for x in phases):
        sys.exit(f"--phases {a.phases!r}: every fraction must lie in [0, 1)")
    with tempfile.TemporaryDirectory() as tmp:
        fine = os.path.join(tmp, "plan.csv")
        p = run(["plan", f"--init={a.init}", f"--goal={a.goal}", "--rate", "20000",
                 "--no-align", "--out", fine, "--json"])
        rows = list(csv.reader(open(fine)))
        header, data = rows[0], rows[1:]
        print(f"T1 {p['t1']:.5f} s, T2 {p['t2']:.5f} s; executed at 500 Hz, mu_true {a.mu_true}")
        for target in phases:
            rest = ((target - p["t1"] / TICK) % 1.0) * TICK
            if rest > TICK - 1e-9:
                rest -= TICK  # T1 on the grid to rounding already
            rest = max(rest, 0.0)
            shifted = os.path.join(tmp, "shifted.csv")
            with open(shifted, "w", newline="") as f:
                w = csv.writer(f)
                w.writerow(header)
                if rest > 1e-12:
                    w.writerow(data[0])  # at rest at the start pose until `rest`
                for r in data:
                    w.writerow([repr(float(r[0]) + rest)] + r[1:])
            s = run(["simulate", "--plan", shifted, "--mu-true", a.mu_true, "--json"])
            phase2 = ((p["t1"] + p["t2"] + rest) / TICK) % 1.0
            print(f"rest {1e3 * rest:.3f} ms: T1 at {target:.3f} of a tick, T1+T2 at {phase2:.2f}:"
                  f" {s['final_error_mm']:.3f} mm / {s['final_error_deg']:.3f} deg")


if __name__ == "__main__":
    main()
