"""Benchmark of the simulator's execution paths, side by side in one run.

Usage: ``python bench/run.py [options]`` from the repository root (see bench/README.md).

The canonical case is the preset ``paper-circle-2d`` (computed torque, continuous
control, RK4, dt = 0.01 s) run for 1,000,000 steps (10,000 s of model time).  One
line per path::

    path=<name> steps=<N> seconds=<wall> steps_per_second=<rate> x=<final x> y=<final y>

for the C implementation in bench/c/ (built here with the system C compiler, -O2),
the NumPy reference path (on fewer steps: its rate is what counts), the compiled
path (warm) and the batch path (64 scenarios, vehicle-steps).  Then ``ratio_to_c``,
the batch speed-up, and the end-to-end wall time of ``auvsim simulate
paper-circle-2d`` with an empty Numba cache (cold) and a filled one (warm).  Each
timed path runs ``--repeat`` times, interleaved, and the best time is kept: the
machine may be shared, and the ratios are what the floors are about.
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from auvsim import load_scenario, simulate
from auvsim.simulation.compiled import simulate_compiled
from auvsim.simulation.simulator import simulate_batch
from auvsim.simulation.compiled.layout import VEHICLE_KEYS
from auvsim.vehicles.model import Plant
from auvsim.vehicles.partition import partition
from auvsim.simulation.limits import DIVERGENCE_LIMITS
from auvsim.vehicles.state import STATE_NAMES
from auvsim.simulation.six_dof import LinearFeedback6, simulate6
from auvsim.vehicles.body6 import load_vehicle6
from auvsim.vehicles.model6 import model6

HERE = Path(__file__).resolve().parent
C_SOURCE = HERE / "c" / "canonical.c"
BUILD = HERE / "build"
#: (name, extra compiler flags); the ratio uses the first, a straightforward -O2 build.
C_BUILDS = (("c", ["-O2"]), ("c-O3-native", ["-O3", "-march=native"]))
FLOORS = {"ratio_to_c": 0.5, "batch_speedup": 1.5, "warm_end_to_end_seconds": 3.0}


def line(path: str, steps: int, seconds: float, x: float, y: float) -> str:
    return (f"path={path} steps={steps} seconds={seconds:.4f} steps_per_second={steps / seconds:.0f} "
            f"x={x:.12f} y={y:.12f}")


def canonical(steps: int, record_every: int):
    s = load_scenario("paper-circle-2d")
    return s.replace(duration=steps * s.dt, record_every=record_every, path="compiled")


def write_case(s, path: Path) -> None:
    """The numbers bench/c/canonical.c reads, in its order."""
    model = s.model_vehicle()
    part = partition(model, s.actuated)
    tr = s.trajectory
    numbers = [s.n_steps, s.record_every, s.dt, *s.x0,
               *[getattr(s.vehicle, k) for k in VEHICLE_KEYS], *Plant(s.vehicle).M_inv.ravel(),
               *[getattr(model, k) for k in VEHICLE_KEYS], *part.M_bar.ravel(), *part.K.ravel(),
               s.controller.kp, s.controller.kd, *tr.center, tr.radius, tr.omega, tr.phase,
               *[DIVERGENCE_LIMITS[n] for n in STATE_NAMES]]
    path.write_text(" ".join(repr(float(v)) for v in numbers) + "\n")


def build_c() -> dict[str, Path]:
    """Compile the C case with every flag set of C_BUILDS; {} when there is no C compiler."""
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if cc is None:
        return {}
    BUILD.mkdir(exist_ok=True)
    out = {}
    for name, flags in C_BUILDS:
        exe = BUILD / f"canonical-{name}"
        cmd = [cc, *flags, "-std=c99", "-o", str(exe), str(C_SOURCE), "-lm"]
        done = subprocess.run(cmd, capture_output=True, text=True)
        if done.returncode != 0:
            print(f"# {' '.join(cmd)} failed: {done.stderr.strip()}")
            continue
        print(f"# built {name}: {' '.join(cmd)}")
        out[name] = exe
    return out


def run_c(exe: Path, case: Path) -> tuple[float, float, float]:
    """(seconds of the integration loop, final x, final y) of one C run."""
    text = subprocess.run([str(exe), str(case)], capture_output=True, text=True, check=True).stdout
    fields = dict(item.split("=", 1) for item in text.split())
    return float(fields["seconds"]), float(fields["x"]), float(fields["y"])


def timed(func, *args, **kwargs):
    start = time.perf_counter()
    value = func(*args, **kwargs)
    return time.perf_counter() - start, value


def batch_scenarios(n: int, steps: int, record_every: int) -> list:
    """``n`` variants of the canonical case: two vehicles, different seeds and initial states."""
    s = canonical(steps, record_every)
    vehicles = ("vu2023", "vu2023-consistent")
    return [s.replace(vehicle=vehicles[k % 2], seed=k, name=f"batch-{k}",
                      x0=(11.0 + 0.05 * k, 0.1 * (k % 5), 0.0, 0.01 * k, 0.0, 0.0, 0.0, 0.0))
            for k in range(n)]


def six_dof_case():
    """REMUS 100 at 1.5 m/s turning at 0.05 rad/s under surge, heading, depth and pitch feedback."""
    K = np.zeros((6, 12))
    K[0, 6], K[5, 5], K[5, 11], K[2, 2], K[2, 8], K[4, 4], K[4, 10] = 20, 100, 40, 30, 40, 300, 60
    law = LinearFeedback6(tau0=(1.62 * 1.5 ** 2, 0, 0, 0, 0, 0), K=K, x_ref=(0,) * 6 + (1.5,) + (0,) * 5,
                          x_ref_rate=(0,) * 5 + (0.05,) + (0,) * 6)
    return model6(load_vehicle6("remus100")), np.r_[np.zeros(6), 1.5, np.zeros(5)], law


def end_to_end(cache_dir: Path, out_dir: Path) -> float:
    """Wall time [s] of ``auvsim simulate paper-circle-2d`` (figures on) with NUMBA_CACHE_DIR=cache_dir."""
    exe = shutil.which("auvsim")
    cmd = [exe] if exe else [sys.executable, "-m", "auvsim"]
    cmd += ["simulate", "paper-circle-2d", "--out", str(out_dir), "--force", "--quiet"]
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache_dir), "MPLBACKEND": "Agg"}
    start = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, capture_output=True)
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, default=1_000_000, help="steps of the canonical case (default 10^6)")
    p.add_argument("--record-every", type=int, default=100, help="stored history decimation (default 100)")
    p.add_argument("--reference-steps", type=int, default=20_000, help="steps of the reference path run")
    p.add_argument("--batch", type=int, default=64, help="scenarios in the batch (default 64)")
    p.add_argument("--batch-steps", type=int, default=100_000, help="steps per batch scenario")
    p.add_argument("--workers", type=int, default=None, help="batch threads (default: Numba's thread count)")
    p.add_argument("--repeat", type=int, default=3, help="runs per timed path; the best is kept")
    p.add_argument("--no-cli", action="store_true", help="skip the end-to-end `auvsim simulate` timings")
    p.add_argument("--strict", action="store_true", help="exit 1 when a floor is missed")
    args = p.parse_args(argv)

    import numba

    workers = args.workers or numba.get_num_threads()
    print(f"# cores available: {len(os.sched_getaffinity(0))}, batch workers: {workers}, "
          f"load average: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print(f"# canonical: paper-circle-2d, computed-torque, continuous, rk4, dt=0.01 s, {args.steps} steps, "
          f"history every {args.record_every} steps; best of {args.repeat}")
    s = canonical(args.steps, args.record_every)
    simulate_compiled(s.replace(duration=1.0))  # load the kernel (compiles it if the cache is empty)
    m6, x6, law6 = six_dof_case()
    six_compile, _ = timed(simulate6, m6, x6, 0.01, 0.01, law6)  # the 6-DOF engine is compiled on first use
    actuators6 = load_vehicle6("remus100").actuators  # propeller, rudder, stern planes
    a06 = [math.sqrt(3.86 / actuators6[0].k_T), 0.0, 0.0]

    results: dict[str, float] = {}
    executables = build_c()
    with tempfile.TemporaryDirectory() as tmp:
        case = Path(tmp) / "case.txt"
        write_case(s, case)
        best: dict[str, tuple[float, float, float]] = {}
        batch = batch_scenarios(args.batch, args.batch_steps, args.record_every)
        for _ in range(args.repeat):
            for name, exe in executables.items():
                run = run_c(exe, case)
                best[name] = min(best.get(name, run), run)
            seconds, r = timed(simulate, s)
            best["compiled"] = min(best.get("compiled", (np.inf,)), (seconds, r.eta[-1, 0], r.eta[-1, 1]))
            sec6, r6 = timed(simulate6, m6, x6, args.steps * 0.01, 0.01, law6, record_every=args.record_every)
            best["compiled-6dof"] = min(best.get("compiled-6dof", (np.inf,)), (sec6, r6.x[-1, 0], r6.x[-1, 1]))
            sec6a, r6a = timed(simulate6, m6, x6, args.steps * 0.01, 0.01, law6, record_every=args.record_every,
                               actuators=actuators6, a0=a06)
            best["compiled-6dof-actuators"] = min(best.get("compiled-6dof-actuators", (np.inf,)),
                                                  (sec6a, r6a.x[-1, 0], r6a.x[-1, 1]))
            seconds, rs = timed(simulate_batch, batch, workers=workers)
            best["batch"] = min(best.get("batch", (np.inf,)), (seconds, rs[0].eta[-1, 0], rs[0].eta[-1, 1]))
        ref_s = s.replace(duration=args.reference_steps * s.dt, path="reference")
        seconds, ref = timed(simulate, ref_s)
        check = simulate(ref_s.replace(path="compiled"))

    for name, exe in executables.items():
        print(line(name, args.steps, *best[name]))
    print(line("reference", args.reference_steps, seconds, ref.eta[-1, 0], ref.eta[-1, 1]))
    print(f"# reference path: {seconds * args.steps / args.reference_steps:.0f} s projected for {args.steps} "
          f"steps; its final state equals the compiled path's after {args.reference_steps} steps: "
          f"{bool(np.array_equal(ref.x[-1], check.x[-1]))}")
    print(line("compiled", args.steps, *best["compiled"]))
    print(line("compiled-6dof", args.steps, *best["compiled-6dof"]))
    print(line("compiled-6dof-actuators", args.steps, *best["compiled-6dof-actuators"]))
    print(f"ratio_actuators_6dof={best['compiled-6dof'][0] / best['compiled-6dof-actuators'][0]:.3f}  # the same "
          "REMUS turn through its propeller, rudder and stern planes (lags, limits, allocation) over ideal forces")
    ref6_steps = max(1, args.reference_steps // 10)
    sec6, _ = timed(simulate6, m6, x6, ref6_steps * 0.01, 0.01, law6, record_every=args.record_every, path="reference")
    print(f"path=reference-6dof steps={ref6_steps} seconds={sec6:.4f} steps_per_second={ref6_steps / sec6:.0f}")
    print(f"ratio_6dof_to_4dof={best['compiled'][0] / best['compiled-6dof'][0]:.3f}  # compiled 6-DOF steps/s "
          f"(REMUS 100, 18 terms, linear feedback) over the compiled 4-DOF canonical case; first 6-DOF call "
          f"{six_compile:.1f} s (a compile unless the disk cache holds the engine)")
    total = args.batch * (args.batch_steps)
    print(line("batch", total, *best["batch"]))

    compiled_rate = args.steps / best["compiled"][0]
    if "c" in best:
        results["ratio_to_c"] = compiled_rate / (args.steps / best["c"][0])
        dx = max(abs(best["c"][1] - best["compiled"][1]), abs(best["c"][2] - best["compiled"][2]))
        print(f"ratio_to_c={results['ratio_to_c']:.3f}")
        print(f"# ratio_to_c: compiled path over the -O2 C build; the C final x, y differ from the compiled "
              f"path's by {dx:.3g} m")
    else:
        print("ratio_to_c=n/a  # no C compiler found")
    results["batch_speedup"] = (total / best["batch"][0]) / compiled_rate
    print(f"batch_speedup={results['batch_speedup']:.3f}  # batch vehicle-steps/s over the compiled "
          f"single-scenario rate, {args.batch} scenarios x {args.batch_steps} steps on {workers} workers")

    if not args.no_cli:
        with tempfile.TemporaryDirectory() as tmp:
            cache, out = Path(tmp) / "numba-cache", Path(tmp) / "out"
            cold = end_to_end(cache, out)
            warm = min(end_to_end(cache, out) for _ in range(args.repeat))
        results["warm_end_to_end_seconds"] = warm
        print(f"end_to_end=cold seconds={cold:.3f} command=\"auvsim simulate paper-circle-2d\" (empty Numba cache)")
        print(f"end_to_end=warm seconds={warm:.3f} command=\"auvsim simulate paper-circle-2d\" (best of {args.repeat})")

    failed = []
    for key, floor in FLOORS.items():
        if key not in results:
            continue
        ok = results[key] < floor if key.endswith("seconds") else results[key] >= floor
        failed += [] if ok else [key]
        relation = "<" if key.endswith("seconds") else ">="
        print(f"# floor {key} {relation} {floor}: {'pass' if ok else 'FAIL'} ({results[key]:.3f})")
    return 1 if (failed and args.strict) else 0


if __name__ == "__main__":
    sys.exit(main())
