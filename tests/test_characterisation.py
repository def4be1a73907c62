"""Characterisation: every preset and built-in controller gives the results captured before the redesign.

``tests/data/characterisation.json`` holds, for each shipped preset, each built-in controller,
continuous and sampled (0.05 s) control and both engines, the final state, the final applied force
and the metrics of a 60 s run, captured on main before the code was moved
(``tests/data/capture_characterisation.py``).  A refactoring changes the structure, not the results.
Every compiled case runs; the reference engine, about 100 times slower, runs one preset per
controller and control mode, so the suite stays short.  Each value must agree to 1e-9 of its size,
with an absolute floor of 1e-9 in its own unit for values that are themselves round-off (a final
error of 3e-12 m), plus ten times its measured *spread*: the largest deviation that moving the
initial state by a few ulps produces (``tests/data/measure_conditioning.py``).  For most cases the
spread is round-off (1e-12 or less) and 1e-9 is the bound.  Sliding mode sampled at 0.05 s on the
paper's presets is not: its sign function turns an ulp of difference (another CPU's libm or SIMD
code) into a switch on the other side and a final state that differs by up to 1e-2, so it is held to
what its own arithmetic can promise.  The data were captured on a CPU with AVX-512; CI's may differ.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

import auvsim
from auvsim.control import CONTROLLERS

DATA = json.loads((Path(__file__).parent / "data" / "characterisation.json").read_text())
RTOL = ATOL = 1e-9
#: Multiple of a case's measured ulp-perturbation spread that its values may differ by in addition.
SPREAD_MARGIN = 10.0
#: Metrics added after the data were captured (issue 9): not characterised, but no other is missing.
NEW_METRICS = {"saturation_fraction"}
#: Controllers added after the capture, so without a result of main: the heading autopilot needs yaw
#: actuated and no preset actuates it; tests/test_autopilot.py checks it.
NEW_CONTROLLERS = {"heading-autopilot"}


def _selected(cases):
    """Every compiled case, and of the reference engine (about 100 times slower) one preset per
    controller and control mode, cycling through the presets so that each preset is run too."""
    presets = sorted({c["preset"] for c in cases})
    controllers = sorted({c["controller"] for c in cases})
    controls = ("continuous", "sampled")

    def kept(c):
        if c["path"] == "compiled":
            return True
        k = 2 * controllers.index(c["controller"]) + controls.index(c["control"])
        return c["preset"] == presets[k % len(presets)]
    return [c for c in cases if kept(c)]


def _id(case):
    return f"{case['preset']}-{case['controller']}-{case['control']}-{case['path']}"


def _close(actual, expected, spread=0.0):
    if expected is None:  # captured as NaN or an infinity
        return actual is None or not math.isfinite(actual)
    return math.isfinite(actual) and abs(actual - expected) <= RTOL * abs(expected) + ATOL + SPREAD_MARGIN * spread


def test_the_data_cover_every_preset_and_controller():
    """A preset or a controller added since the capture must be captured too, not left unchecked."""
    assert {c["preset"] for c in DATA["cases"]} == set(auvsim.scenario_presets())
    assert {c["controller"] for c in DATA["cases"]} == set(CONTROLLERS) - NEW_CONTROLLERS
    assert len(DATA["cases"]) == len(auvsim.scenario_presets()) * len(set(CONTROLLERS) - NEW_CONTROLLERS) * 2 * 2


@pytest.mark.parametrize("case", _selected(DATA["cases"]), ids=_id)
def test_the_run_gives_the_captured_results(case):
    s = auvsim.load_scenario(case["preset"])
    period = 0.05 if case["control"] == "sampled" else None
    scenario = s.replace(controller=case["controller"], duration=case["duration"], path=case["path"],
                         control=case["control"], control_period=period)
    if "error" in case:
        with pytest.raises((ValueError, TypeError)) as info:
            auvsim.simulate(scenario)
        assert f"{type(info.value).__name__}: {info.value}" == case["error"]
        return
    r = auvsim.simulate(scenario)
    assert r.path == case["path"] and bool(r.success) == case["success"] and r.t.size == case["samples"]
    bad, spread = [], case["spread"]
    for name, row in (("final_eta", r.eta[-1]), ("final_nu", r.nu[-1]), ("final_tau", r.tau[-1])):
        bad += [f"{name}[{i}] = {a!r}, captured {e!r}" for i, (a, e) in enumerate(zip(row, case[name]))
                if not _close(float(a), e, spread.get(f"{name}[{i}]", 0.0))]
    assert set(r.metrics) - set(case["metrics"]) == NEW_METRICS
    bad += [f"{k} = {r.metrics[k]!r}, captured {e!r}" for k, e in case["metrics"].items()
            if not _close(float(r.metrics[k]), e, spread.get(k, 0.0))]
    assert not bad, "; ".join(bad)


def test_only_the_switching_cases_are_ill_conditioned():
    """The spread allowance is an exception: every case but sampled sliding mode on the paper's presets
    is held to round-off, so a refactoring that changes a result cannot hide behind it."""
    loose = {(c["preset"], c["controller"], c["control"]) for c in DATA["cases"]
             if max(c.get("spread", {}).values(), default=0.0) > 1e-10}
    assert loose == {(p, "sliding-mode", "sampled")
                     for p in ("paper-circle-2d", "paper-circle-2d-disturbed", "paper-circle-3d")}
    assert all("spread" in c for c in DATA["cases"] if "error" not in c)
