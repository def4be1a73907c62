"""Measure how well conditioned each characterisation case is (run after capture_characterisation.py).

A closed loop whose law switches (sliding mode with a sign function, sampled at 0.05 s) amplifies
an ulp-level difference of its arithmetic, such as another CPU's libm or SIMD code gives, into a
visible one: a command that falls on the other side of a switch changes the rest of the run.  For
every case this script runs the compiled engine again from initial states moved by a few ulps and
records, for each captured value, the largest deviation from the unperturbed run.  The test allows
that spread (times a margin) on top of its 1e-9 tolerance, so a well-conditioned case is still held
to 1e-9 and a chattering one to what its own arithmetic can promise.  Usage:
``python tests/data/measure_conditioning.py`` (rewrites the ``spread`` entries of characterisation.json).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

import auvsim

DATA = Path(__file__).with_name("characterisation.json")
#: Perturbations of the initial state, in units of its own ulp (np.spacing), one state at a time:
#: several independent ways for a last bit to differ.
ULPS = (1, -1, 4, -4)


def _values(r):
    out = {f"final_eta[{i}]": float(v) for i, v in enumerate(r.eta[-1])}
    out |= {f"final_nu[{i}]": float(v) for i, v in enumerate(r.nu[-1])}
    out |= {f"final_tau[{i}]": float(v) for i, v in enumerate(r.tau[-1])}
    return out | {k: float(v) for k, v in r.metrics.items()}


def _scenario(case):
    s = auvsim.load_scenario(case["preset"])
    period = 0.05 if case["control"] == "sampled" else None
    return s.replace(controller=case["controller"], duration=case["duration"], path="compiled",
                     control=case["control"], control_period=period)


def spread(case) -> dict[str, float]:
    """Largest deviation of each value over the perturbed runs (zero for a perfectly conditioned one)."""
    s = _scenario(case)
    nominal = _values(auvsim.simulate(s))
    x0 = np.asarray(s.x0, dtype=float)
    worst = dict.fromkeys(nominal, 0.0)
    for k in ULPS:
        for i in range(x0.size):
            x = x0.copy()
            x[i] += k * np.spacing(max(abs(x[i]), 1e-3))
            for name, value in _values(auvsim.simulate(s.replace(x0=tuple(x)))).items():
                if math.isfinite(value) and math.isfinite(nominal[name]):
                    worst[name] = max(worst[name], abs(value - nominal[name]))
    return worst


def main() -> None:
    data = json.loads(DATA.read_text())
    for case in data["cases"]:
        if "error" in case:
            continue
        case["spread"] = {k: v for k, v in spread(case).items() if v > 0.0}
        print(case["preset"], case["controller"], case["control"], case["path"],
              f"largest spread {max(case['spread'].values(), default=0.0):.3g}")
    DATA.write_text(json.dumps(data, indent=1) + "\n")


if __name__ == "__main__":
    main()
