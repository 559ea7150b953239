#!/usr/bin/env python3
"""One sitting: CommonRoad's multi-body model in Python against the plant's 14-DOF step.

CommonRoad's vehicle models (`commonroad-vehicle-models` 3.0.2, TUM) are what a user would run
instead of this crate: their multi-body model (`vehicle_dynamics_mb`, 29 states, Pacejka tires)
is the peer of the 14-DOF model. This script integrates it with fixed-step RK4 at 0.5 ms for 1 s
of simulation (2000 steps) in pure Python, times the plant's 14-DOF step (RK4, magic-formula
tires, outputs, the bench's varying steering input) with `plant/examples/step_profile.rs`, and
prints both and their ratio, with the machine and the date. The two take turns, `--rounds`
times, and the ratio is of the medians, so that a noisy machine's load falls on both alike.

    python3 -m venv /tmp/cr && /tmp/cr/bin/pip install commonroad-vehicle-models==3.0.2
    /tmp/cr/bin/python benches/commonroad_compare.py          # from the repository root

It builds the example with `cargo build --release -p plant --example step_profile` first.
"""

import argparse
import datetime
import math
import os
import platform
import re
import statistics
import subprocess
import sys
import time

try:
    from vehiclemodels.init_mb import init_mb
    from vehiclemodels.parameters_vehicle2 import parameters_vehicle2
    from vehiclemodels.vehicle_dynamics_mb import vehicle_dynamics_mb
except ImportError:
    sys.exit("needs CommonRoad's vehicle models: pip install commonroad-vehicle-models==3.0.2")

STEP = 0.0005  # s, the plant's step
DURATION = 1.0  # s of simulation


def rk4_step(f, x, u, p, h):
    """One classical RK4 step of x' = f(x, u, p), the input held."""
    k1 = f(x, u, p)
    k2 = f([xi + 0.5 * h * ki for xi, ki in zip(x, k1)], u, p)
    k3 = f([xi + 0.5 * h * ki for xi, ki in zip(x, k2)], u, p)
    k4 = f([xi + h * ki for xi, ki in zip(x, k3)], u, p)
    return [xi + h / 6.0 * (a + 2.0 * b + 2.0 * c + d) for xi, a, b, c, d in zip(x, k1, k2, k3, k4)]


def commonroad_us_per_step():
    """Wall time of one RK4 step of CommonRoad's multi-body model [µs], and its final state."""
    p = parameters_vehicle2()
    # 20 m/s straight (sx, sy, δ, v, ψ, ψ̇, β), then the plant bench's kind of manoeuvre: a
    # steering-rate sine (CommonRoad's input is the steering rate and the acceleration).
    x = init_mb([0.0, 0.0, 0.0, 20.0, 0.0, 0.0, 0.0], p)
    steps = round(DURATION / STEP)
    start = time.perf_counter()
    for k in range(steps):
        t = k * STEP
        u = [0.07 * math.cos(t), 0.1]
        x = rk4_step(vehicle_dynamics_mb, x, u, p, STEP)
    elapsed = time.perf_counter() - start
    if not all(math.isfinite(v) for v in x):
        sys.exit("CommonRoad's model diverged")
    return elapsed * 1e6 / steps, x


def plant_us_per_step(binary):
    """Wall time of one plant 14-DOF step [µs] over 10 s of simulation (20 000 steps)."""
    out = subprocess.run(
        [binary, "fourteen_dof", "20000", "varying"], check=True, capture_output=True, text=True
    ).stdout
    m = re.search(r"([0-9.]+) µs a step", out)
    if not m:
        sys.exit(f"unexpected output of {binary}: {out}")
    return float(m.group(1))


def machine():
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            names = [l.split(":", 1)[1].strip() for l in f if l.startswith("model name")]
        cpu = f"{names[0]} x {len(names)}" if names else cpu
    except OSError:
        pass
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return f"{platform.node()}: {cpu}, Linux {platform.release()}, load average {load:.2f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5, help="alternating rounds of both (5)")
    ap.add_argument("--no-build", action="store_true", help="use the built example as it is")
    args = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    if not args.no_build:
        subprocess.run(
            ["cargo", "build", "--release", "-q", "-p", "plant", "--example", "step_profile"],
            check=True,
            cwd=root,
        )
    binary = os.path.join(root, "target", "release", "examples", "step_profile")
    python, rust = [], []
    for _ in range(args.rounds):
        us, _ = commonroad_us_per_step()
        python.append(us)
        rust.append(plant_us_per_step(binary))
    py, rs = statistics.median(python), statistics.median(rust)
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    print(f"{now}, {machine()}")
    print(f"CommonRoad multi-body model, Python {platform.python_version()}, RK4 at 0.5 ms, 1 s: "
          f"{py:.1f} µs a step (median of {args.rounds}; {min(python):.1f}-{max(python):.1f})")
    print(f"plant 14-DOF step (RK4, magic formula, outputs): {rs:.3f} µs a step "
          f"(median of {args.rounds}; {min(rust):.3f}-{max(rust):.3f})")
    print(f"ratio: {py / rs:.0f} times faster")


if __name__ == "__main__":
    main()
