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
C_MISSION = HERE / "c" / "mission.c"
BUILD = HERE / "build"
#: (name, extra compiler flags); the ratio uses the first, a straightforward -O2 build.
C_BUILDS = (("c", ["-O2"]), ("c-O3-native", ["-O3", "-march=native"]))
FLOORS = {"ratio_to_c": 0.5, "batch_speedup": 1.5, "warm_end_to_end_seconds": 3.0, "mission_ratio_to_c": 0.5}
#: The mission: REMUS 100 through the SIMremus100 waypoints (ALOS, fins and propeller), until its last waypoint.
MISSION = "remus-waypoints"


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


def build_c(source: Path = C_SOURCE) -> dict[str, Path]:
    """Compile the C case ``source`` with every flag set of C_BUILDS; {} when there is no C compiler."""
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if cc is None:
        return {}
    BUILD.mkdir(exist_ok=True)
    out = {}
    for name, flags in C_BUILDS:
        exe = BUILD / f"{source.stem}-{name}"
        cmd = [cc, *flags, "-std=c99", "-o", str(exe), str(source), "-lm"]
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


def mission_case():
    """The mission scenario and the arguments of its compiled run (auvsim.simulation.six_dof's, as they are packed)."""
    from auvsim.simulation.scenario6 import load_scenario6, start_commands
    from auvsim.simulation.six_dof import _prepare

    s = load_scenario6(MISSION)
    vehicle = s.trimmed_vehicle()
    law, actuators, x0 = s.law(vehicle), s.actuators(), s.start()
    a0 = start_commands(law, actuators, x0, s.current, vehicle)
    args = _prepare(model6(vehicle), x0, s.duration, s.dt, law, s.current, s.record_every, "compiled", actuators, a0)
    return s, (model6(vehicle), x0, law, actuators, a0), args


def write_mission_case(args, path: Path) -> None:
    """The numbers bench/c/mission.c reads, in its order: the layouts, then the packed blocks."""
    from auvsim.actuators.body import FIN, MIN_FIN_SPEED, PROPELLER
    from auvsim.control import path_following6 as pf
    from auvsim.guidance.los import PATH
    from auvsim.simulation.integrate6 import ACTUATOR_KINDS6
    from auvsim.actuators.body import Fin, Propeller
    from auvsim.vehicles.kernels6 import MAX_FACTORS, MODEL6, TERM_SIZE
    from auvsim.vehicles.model6 import MAX_PITCH

    fixed = {"M": 0, "M_inv": 36, "W": 72, "B": 73, "r_g": 74, "r_b": 77, "n_terms": 80, "size": 81}
    if dict(MODEL6) != fixed:  # mission.c reads the model block at these offsets
        raise RuntimeError(f"MODEL6 changed ({dict(MODEL6)}): update bench/c/mission.c")
    L = pf.PATH_LAW
    q = args[1]
    if q[L["path"] + PATH["kind"]] != 0.0 or len(pf.PATH_STATES) != 8 or len(pf.PATH_OUTPUTS) != 6:
        raise RuntimeError("bench/c/mission.c flies a waypoint path with 8 law states and 6 outputs: update it")
    layout = [TERM_SIZE, MAX_FACTORS, ACTUATOR_KINDS6.index(Fin), ACTUATOR_KINDS6.index(Propeller),
              *(FIN[k] for k in ("time_constant", "max_angle", "max_rate", "force", "primary")),
              *(PROPELLER[k] for k in ("time_constant", "max_speed", "k_T", "k_Q", "k_Tu", "k_Qu")),
              *(L["path"] + PATH[k] for k in ("n", "radius", "finish", "wp")),
              *(L[k] for k in ("guidance", "lookahead", "kappa", "gamma", "speed", "X_ff", "heading", "heading_gains",
                               "k_u", "k_ui", "omega_f", "zeta_f", "lookahead_z", "k_zi", "max_pitch",
                               "pitch_time_constant", "max_pitch_rate", "k_theta", "k_q")),
              MAX_PITCH, pf._SATURATED, MIN_FIN_SPEED]
    p, q, pa, ia, Vc, x0, dt, n_steps, record_every, _, limits, _, _ = args
    numbers = [*layout]
    for block in (p, q, pa, ia):
        numbers += [len(block), *block]
    numbers += [*Vc, len(x0), *x0, dt, n_steps, record_every, *limits]
    path.write_text(" ".join(repr(float(v)) for v in numbers) + "\n")


def run_mission_c(exe: Path, case: Path) -> tuple[float, int, float, float, str]:
    """(seconds of the loop, steps, final x, final y, status) of one C mission."""
    text = subprocess.run([str(exe), str(case)], capture_output=True, text=True, check=True).stdout
    fields = dict(item.split("=", 1) for item in text.split())
    return float(fields["seconds"]), int(fields["steps"]), float(fields["x"]), float(fields["y"]), fields["status"]


def end_to_end(cache_dir: Path, out_dir: Path) -> float:
    """Wall time [s] of ``auvsim simulate paper-circle-2d`` (figures on) with NUMBA_CACHE_DIR=cache_dir."""
    exe = shutil.which("auvsim")
    cmd = [exe] if exe else [sys.executable, "-m", "auvsim"]
    cmd += ["simulate", "paper-circle-2d", "--out", str(out_dir), "--force", "--quiet"]
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache_dir), "MPLBACKEND": "Agg"}
    start = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, capture_output=True)
    return time.perf_counter() - start


def mission(args, workers: int, results: dict[str, float]) -> None:
    """The remus-waypoints mission on the reference, compiled and batch paths and in C, side by side."""
    from auvsim.simulation.six_dof import simulate6, simulate6_batch

    s, (model, x0, law, actuators, a0), prepared = mission_case()
    compiled = simulate6(model, x0, s.duration, s.dt, law, current=s.current, record_every=s.record_every,
                         actuators=actuators, a0=a0)  # warm (a compile unless the disk cache holds the engine)
    steps = int(round(compiled.t[-1] / s.dt))
    executables = build_c(C_MISSION)
    best: dict[str, tuple] = {}
    with tempfile.TemporaryDirectory() as tmp:
        case = Path(tmp) / "mission.txt"
        write_mission_case(prepared, case)
        for _ in range(args.repeat):
            for name, exe in executables.items():
                run = run_mission_c(exe, case)
                best[name] = min(best.get(name, run), run)
            seconds, r = timed(simulate6, model, x0, s.duration, s.dt, law, current=s.current,
                               record_every=s.record_every, actuators=actuators, a0=a0)
            best["compiled"] = min(best.get("compiled", (np.inf,)), (seconds, r.x[-1, 0], r.x[-1, 1]))
            n = args.batch // 4 or 1
            x0s = [x0 + np.r_[0.0, 0.2 * k, np.zeros(10)] for k in range(n)]
            seconds, rs = timed(simulate6_batch, model, x0s, s.duration, s.dt, law, s.current, s.record_every,
                                workers=workers, actuators=actuators, a0=a0)
            vehicle_steps = sum(int(round(b.t[-1] / s.dt)) for b in rs)
            best["batch"] = min(best.get("batch", (np.inf,)), (seconds, vehicle_steps))
        ref_steps = max(1, args.reference_steps // 10)
        sec_ref, _ = timed(simulate6, model, x0, ref_steps * s.dt, s.dt, law, current=s.current,
                           record_every=s.record_every, actuators=actuators, a0=a0, path="reference")
    print(f"# mission: {MISSION}, REMUS 100 through {s.guidance.path.legs} legs (ALOS, propeller, rudder, stern "
          f"planes) until its last waypoint: {steps} steps, {compiled.t[-1]:.1f} s of model time; {compiled.message}")
    for name in executables:
        sec, n_c, x_c, y_c, status = best[name]
        print(f"path=mission-{name} steps={n_c} seconds={sec:.4f} steps_per_second={n_c / sec:.0f} x={x_c:.9f} "
              f"y={y_c:.9f} status={status}")
    sec = best["compiled"][0]
    print(f"path=mission-compiled steps={steps} seconds={sec:.4f} steps_per_second={steps / sec:.0f} "
          f"x={best['compiled'][1]:.9f} y={best['compiled'][2]:.9f} model_seconds_per_wall_second="
          f"{compiled.t[-1] / sec:.0f}")
    print(f"path=mission-reference steps={ref_steps} seconds={sec_ref:.4f} steps_per_second={ref_steps / sec_ref:.0f}")
    sec_b, n_b = best["batch"]
    print(f"path=mission-batch runs={args.batch // 4 or 1} vehicle_steps={n_b} seconds={sec_b:.4f} "
          f"steps_per_second={n_b / sec_b:.0f} workers={workers}")
    if "c" in best:
        results["mission_ratio_to_c"] = (steps / sec) / (best["c"][1] / best["c"][0])
        dx = math.hypot(best["c"][2] - best["compiled"][1], best["c"][3] - best["compiled"][2])
        print(f"mission_ratio_to_c={results['mission_ratio_to_c']:.3f}  # compiled mission steps/s over the -O2 C "
              f"twin's; their final positions differ by {dx:.3g} m after {steps} steps")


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

    mission(args, workers, results)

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
