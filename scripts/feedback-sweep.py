#!/usr/bin/env python3
"""What feedback during the slide needs: the first-shot error of the §IX-A regrasp planned
at μ 0.16 in worlds 12 % less and more frictional (0.141, 0.179), one setting varied at a
time from the base (hand+grip, vision 0.2 mm at 500 Hz, 2 ms late, a 50 Hz force finger).
Prints markdown tables: by mode, by μ_true across ±12 %, by sensing rate, noise, latency, force
bandwidth, with a pad slip sensor beside the camera, by the error dynamics' bandwidth, and the
plan's reserve (plan length against landing error).

Run after a release build: python3 scripts/feedback-sweep.py [--bin target/release/slidegrasp]
"""
import argparse
import json
import os
import subprocess
import tempfile
from concurrent.futures import ThreadPoolExecutor

BASE = {
    "mode": "hand+grip",
    "actuation": "force",
    "rate_hz": 500.0,
    "latency_ms": 2.0,
    "vision_mm": 0.2,
    "force_bandwidth_hz": 50.0,
    "reserve": None,
    "bandwidth_hz": 12.0,
    "slip_noise_mm_s": None,
    "seed": 1,
}


def toml(s, mu_true):
    reserve = "" if s["reserve"] is None else f"reserve = {s['reserve']}\n"
    slip = ("" if s["slip_noise_mm_s"] is None
            else f"slip_sensor = true\nslip_noise_mm_s = {s['slip_noise_mm_s']}\n")
    return f"""seed = {s['seed']}
[grasp]
initial = [-0.011, -0.022, 164.0]
goal = [0.0, 0.0, 180.0]
[friction]
mu_plan = 0.16
mu_true = {mu_true}
[loop]
max_iterations = 1
[noise]
vision_mm = {s['vision_mm']}
[sensing]
rate_hz = {s['rate_hz']}
latency_ms = {s['latency_ms']}
{slip}[gripper]
actuation = "{s['actuation']}"
force_bandwidth_hz = {s['force_bandwidth_hz']}
[feedback]
mode = "{s['mode']}"
bandwidth_hz = {s['bandwidth_hz']}
{reserve}"""


def run(binary, setting, mu_true, tmp):
    path = os.path.join(tmp, f"s{abs(hash((json.dumps(setting, sort_keys=True), mu_true)))}.toml")
    with open(path, "w") as f:
        f.write(toml(setting, mu_true))
    out = subprocess.run([binary, "scenario", path, "--json", "--no-record"],
                         capture_output=True, text=True)
    try:
        rep = json.loads(out.stdout)
    except json.JSONDecodeError:
        return None
    if not rep.get("iterations"):
        return {"error": [float("nan")] * 2, "t_total": float("nan"), "verdict": rep.get("verdict")}
    it = rep["iterations"][0]
    return {"error": it["error"], "t_total": sum(it["t"]), "verdict": rep["verdict"]["verdict"]}


def row(binary, setting, tmp, pool, trials=3, mus=(0.141, 0.179)):
    """Worst first-shot error over μ_true in `mus` and `trials` noise seeds."""
    jobs = [pool.submit(run, binary, {**setting, "seed": k}, mu, tmp)
            for mu in mus for k in range(1, trials + 1)]
    res = [j.result() for j in jobs]
    res = [r for r in res if r]
    mm = max(r["error"][0] for r in res)
    deg = max(r["error"][1] for r in res)
    return mm, deg, res[0]["t_total"]


def table(binary, key, levels, tmp, pool, **fixed):
    print(f"\n| {key} | worst first-shot error (mm / deg) | T_total (s) |\n|---|---|---|")
    for v in levels:
        mm, deg, t = row(binary, {**BASE, **fixed, key: v}, tmp, pool)
        print(f"| {v} | {mm:.2f} / {deg:.2f} | {t:.3f} |", flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="target/release/slidegrasp")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp, ThreadPoolExecutor(os.cpu_count() or 2) as pool:
        print("| mode | worst first-shot error (mm / deg) | T_total (s) |\n|---|---|---|")
        for mode, act in [("none", "spring"), ("hand", "spring"), ("grip", "force"),
                          ("hand+grip", "force")]:
            mm, deg, t = row(a.bin, {**BASE, "mode": mode, "actuation": act}, tmp, pool)
            print(f"| {mode} | {mm:.2f} / {deg:.2f} | {t:.3f} |", flush=True)
        print("\n| mu_true | worst first-shot error (mm / deg), 5 seeds |\n|---|---|")
        for mu in (0.141, 0.15, 0.155, 0.16, 0.165, 0.17, 0.179):
            mm, deg, _ = row(a.bin, BASE, tmp, pool, trials=5, mus=(mu,))
            print(f"| {mu} | {mm:.2f} / {deg:.2f} |", flush=True)
        table(a.bin, "rate_hz", [100.0, 250.0, 500.0, 1000.0], tmp, pool)
        table(a.bin, "vision_mm", [0.0, 0.2, 0.5, 1.0], tmp, pool)
        table(a.bin, "latency_ms", [0.0, 2.0, 5.0, 10.0, 20.0], tmp, pool)
        table(a.bin, "force_bandwidth_hz", [5.0, 20.0, 50.0, 200.0], tmp, pool)
        print("\n| vision σ (mm) | vision only | + slip sensor 2 mm/s | + slip sensor 10 mm/s |"
              "\n|---|---|---|---|")
        for v in (0.2, 0.5, 1.0):
            cells = []
            for slip in (None, 2.0, 10.0):
                mm, deg, _ = row(a.bin, {**BASE, "vision_mm": v, "slip_noise_mm_s": slip}, tmp, pool)
                cells.append(f"{mm:.2f} / {deg:.2f}")
            print(f"| {v} | " + " | ".join(cells) + " |", flush=True)
        table(a.bin, "bandwidth_hz", [4.0, 8.0, 12.0, 16.0, 24.0], tmp, pool)
        table(a.bin, "reserve", [0.0, 0.05, 0.15, 0.25], tmp, pool)
        table(a.bin, "reserve", [0.0, 0.05, 0.15, 0.25], tmp, pool, mode="hand",
              actuation="spring")


if __name__ == "__main__":
    main()
