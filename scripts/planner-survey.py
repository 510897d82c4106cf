#!/usr/bin/env python3
"""Planner survey: how many regrasps of a fixed pseudo-random set plan, and how long the plans are.

The four benchmark cases (benches/planner.rs) and N regrasps drawn with a fixed seed: initial
contact within x ±15 mm, y ±20 mm, heading 165-195°; a move of 2, 5, 10 or 15 mm in a random
direction and a turn of up to ±8°. Each is planned by `slidegrasp plan --json` on one thread.
Goals beyond γ_max are rejected by the planner's input check and counted as such. The summary
also counts how the plans' SQPs ended (converged, stalled, max-iterations).

    python3 scripts/planner-survey.py [--cases N] [--out results.json] [--compare old.json]
                                      [--instructions] [--binary PATH] [-v]

`--compare` reads an earlier `--out` and reports, over the regrasps both runs planned, the median
ratio of plan lengths (this run / that run), their geometric mean, how many are longer or
shorter by more than 5 %, the ratio of the instruction totals when both runs counted them, and
the cases only one of them planned. `--binary` plans with another build (default
target/release/slidegrasp; copy a build aside to compare it with a later one). Timing
figures are CPU seconds of the child processes on a shared machine: read them as rough.
`--instructions` runs each plan under `valgrind --tool=callgrind` (deterministic instruction
counts, ~30× slower; needs valgrind) and prints the totals of the plans and of the infeasibility
verdicts.
"""
import argparse
import json
import math
import os
import random
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BINARY = os.path.join(ROOT, "target", "release", "slidegrasp")
BENCH = [
    ("-0.011,-0.022,164", "0,0,180", None),
    ("0,0,180", "0.015,0,180", None),
    ("0,0,180", "0,0,200", "0.08"),
    ("0.01,0.005,170", "-0.005,0.01,185", None),
]


def cases(n):
    rng = random.Random(7)
    out = list(BENCH)
    for _ in range(n):
        x0 = rng.uniform(-0.015, 0.015)
        y0 = rng.uniform(-0.02, 0.02)
        t0 = rng.uniform(165, 195)
        d = rng.choice([0.002, 0.005, 0.01, 0.015])
        a = rng.uniform(0, 6.283)
        x1, y1, t1 = x0 + d * math.cos(a), y0 + d * math.sin(a), t0 + rng.uniform(-8, 8)
        out.append((f"{x0:.4f},{y0:.4f},{t0:.1f}", f"{x1:.4f},{y1:.4f},{t1:.1f}", None))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=60)
    ap.add_argument("--out")
    ap.add_argument("--compare")
    ap.add_argument("--instructions", action="store_true")
    ap.add_argument("--binary", default=BINARY)
    ap.add_argument("-v", action="store_true")
    args = ap.parse_args()
    if not os.path.exists(args.binary):
        sys.exit(f"{args.binary} not found: run `cargo build --release` first")
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    results = []
    for i, (init, goal, mu) in enumerate(cases(args.cases)):
        cmd = [args.binary, "plan", "--init", init, "--goal", goal, "--json"]
        cmd += ["--mu", mu] if mu else []
        if args.instructions:
            cmd = ["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null"] + cmd
        before = os.times()
        run = subprocess.run(cmd, capture_output=True, text=True, env=env)
        after = os.times()
        cpu = (after.children_user + after.children_system) - (
            before.children_user + before.children_system
        )
        row = {"case": i, "init": init, "goal": goal, "mu": mu or "default", "cpu_s": cpu}
        if args.instructions:
            refs = [l for l in run.stderr.splitlines() if "I   refs:" in l]
            row["instructions"] = int(refs[-1].split()[-1].replace(",", ""))
        if run.returncode == 0:
            plan = json.loads(run.stdout)
            row.update(
                t_total=plan["t_total"],
                iterations=plan["iterations"],
                refine_iterations=plan["refine_iterations"],
                status=plan["status"],
            )
            # the μ ± 5 % and normal-force ± 5 % forward checks that could not be integrated,
            # and of them those where the perturbed world's plate left the pinch (γ > γ_max,
            # eq. 38: an outcome of the physics, not a failure of the integration)
            failed = {
                k: v["failed"]
                for k, v in plan["sensitivity"].items()
                if isinstance(v, dict) and "failed" in v
            }
            row["sensitivity_failed"] = list(failed)
            row["sensitivity_left_pinch"] = [k for k, v in failed.items() if "gamma_max" in v]
        else:
            row["returncode"] = run.returncode
            err = [l for l in run.stderr.splitlines() if l.startswith("error")]
            row["error"] = err[0] if err else run.stderr.strip()[-200:]
        results.append(row)
        if args.v:
            what = f"T {row['t_total']:.3f} s" if "t_total" in row else row["error"][:90]
            print(f"{i:3d} {init:>22} -> {goal:<22} mu {row['mu']:<7} {cpu * 1e3:5.0f} ms  {what}")
    planned = [r for r in results if "t_total" in r]
    rejected = [r for r in results if "error" in r and "invalid" in r["error"]]
    print(
        f"planned {len(planned)} of {len(results)} ({len(rejected)} rejected as invalid input); "
        f"median T_total {statistics.median(r['t_total'] for r in planned):.3f} s; "
        f"CPU {sum(r['cpu_s'] for r in results):.1f} s; "
        f"{sum(len(r['sensitivity_failed']) for r in planned)} of {4 * len(planned)} "
        "sensitivity runs failed, "
        f"{sum(len(r.get('sensitivity_left_pinch', [])) for r in planned)} of them because the "
        "plate left the pinch (gamma > gamma_max)"
    )
    # how the returned plans' SQPs ended: converged, stalled, or at the iteration cap (the
    # refinement's, mostly: a feasible plan that was still improving)
    statuses = {}
    for r in planned:
        statuses[r["status"]] = statuses.get(r["status"], 0) + 1
    print("SQP status of the plans: " + ", ".join(f"{k} {v}" for k, v in sorted(statuses.items())))
    if args.instructions:
        verdicts = [r for r in results if r.get("returncode") == 1]
        print(
            f"instructions: the {len(planned)} plans "
            f"{sum(r['instructions'] for r in planned) / 1e9:.2f} G, the {len(verdicts)} "
            f"infeasibility verdicts {sum(r['instructions'] for r in verdicts) / 1e9:.2f} G"
        )
    if args.out:
        with open(args.out, "w") as f:
            json.dump(results, f, indent=1)
    if args.compare:
        with open(args.compare) as f:
            old = json.load(f)
        pairs = [(o, n) for o, n in zip(old, results) if "t_total" in o and "t_total" in n]
        only_old = [o["case"] for o, n in zip(old, results) if "t_total" in o and "t_total" not in n]
        only_new = [n["case"] for o, n in zip(old, results) if "t_total" in n and "t_total" not in o]
        ratios = [n["t_total"] / o["t_total"] for o, n in pairs]
        if not ratios:
            sys.exit(f"{args.compare}: no regrasp planned in both runs (another case set?)")
        print(
            f"both planned {len(pairs)}: T_total ratio (this / {args.compare}) median "
            f"{statistics.median(ratios):.3f}, geometric mean "
            f"{statistics.geometric_mean(ratios):.3f}, range {min(ratios):.3f}-{max(ratios):.3f}, "
            f"{sum(r > 1.05 for r in ratios)} longer and {sum(r < 0.95 for r in ratios)} shorter "
            f"by > 5 %; planned only by {args.compare}: {only_old}; only by this run: {only_new}"
        )
        if all("instructions" in r for r in old + results) and len(old) == len(results):
            print(
                "instructions, this / that: "
                f"{sum(r['instructions'] for r in results) / sum(r['instructions'] for r in old):.3f}"
                " (all regrasps); per plan, geometric mean "
                f"{statistics.geometric_mean(n['instructions'] / o['instructions'] for o, n in pairs):.3f}"
            )


if __name__ == "__main__":
    main()
