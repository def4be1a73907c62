"""Characterisation: every preset and built-in controller gives the results captured before the redesign.

``tests/data/characterisation.json`` holds, for each shipped preset, each built-in controller,
continuous and sampled (0.05 s) control and both engines, the final state, the final applied force
and the metrics of a 60 s run, captured on main before the code was moved
(``tests/data/capture_characterisation.py``).  A refactoring changes the structure, not the results.
Every compiled case runs; the reference engine, about 100 times slower, runs one preset per
controller and control mode, so the suite stays short.  Each value must agree to 1e-9 of its size,
with an absolute floor of 1e-9 in its own unit for values that are themselves round-off (a final
error of 3e-12 m).  The tolerance is far above the ulp-level differences between CPUs (the data were
captured on a CPU with AVX-512) and far below any change a modelling or control edit makes.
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


def _close(actual, expected):
    if expected is None:  # captured as NaN or an infinity
        return actual is None or not math.isfinite(actual)
    return math.isfinite(actual) and abs(actual - expected) <= RTOL * abs(expected) + ATOL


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
    bad = []
    for name, row in (("final_eta", r.eta[-1]), ("final_nu", r.nu[-1]), ("final_tau", r.tau[-1])):
        bad += [f"{name}[{i}] = {a!r}, captured {e!r}" for i, (a, e) in enumerate(zip(row, case[name]))
                if not _close(float(a), e)]
    assert set(r.metrics) - set(case["metrics"]) == NEW_METRICS
    bad += [f"{k} = {r.metrics[k]!r}, captured {e!r}" for k, e in case["metrics"].items()
            if not _close(float(r.metrics[k]), e)]
    assert not bad, "; ".join(bad)
