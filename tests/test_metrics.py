"""Metrics on synthetic histories with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvsim.metrics import SETTLING_FRACTION, compute_metrics, position_error


def history(e_x, t, tau=None):
    n = t.size
    eta = np.zeros((n, 4))
    eta[:, 0] = e_x
    eta[:, 2] = 0.1 * np.sin(t)
    eta[:, 3] = 0.01 * t
    nu = np.zeros((n, 4))
    nu[:, 3] = 0.01
    tau = np.zeros((n, 4)) if tau is None else tau
    return t, eta, nu, tau, np.zeros((n, 4))


def test_exponential_decay():
    t = np.linspace(0.0, 20.0, 200001)
    m = compute_metrics(*history(np.exp(-t), t), ("u", "v"))
    assert m["max_position_error"] == 1.0 and m["final_position_error"] == pytest.approx(math.exp(-20))
    # continuous mean of exp(-2t) over [0, T] is (1 - exp(-2T)) / (2T)
    assert m["rmse_position"] == pytest.approx(math.sqrt((1 - math.exp(-40)) / 40), rel=1e-4)
    assert m["settling_time"] == pytest.approx(-math.log(SETTLING_FRACTION), abs=1e-4)
    assert m["heading_drift_rate"] == pytest.approx(0.01)
    assert m["z_min"] == pytest.approx(-0.1, abs=1e-6) and m["z_max"] == pytest.approx(0.1, abs=1e-6)
    assert m["r_min"] == m["r_max"] == 0.01
    assert "u_min" not in m and "x_min" not in m


def test_settling_time_edge_cases():
    t = np.linspace(0.0, 10.0, 101)
    assert compute_metrics(*history(np.zeros_like(t), t), ("u", "v"))["settling_time"] == 0.0
    assert math.isnan(compute_metrics(*history(np.sin(t) + 2.0, t), ("u", "v"))["settling_time"])
    t = np.linspace(0.0, 10.0, 1001)
    m = compute_metrics(*history(np.where(t < 9.99, 0.0, 1.0), t), ("u", "v"))
    assert math.isnan(m["settling_time"])


def test_effort_and_chattering():
    t = np.linspace(0.0, 10.0, 100001)
    tau = np.zeros((t.size, 4))
    tau[:, 0] = 3.0
    tau[:, 1] = np.sin(2 * math.pi * t)  # 10 periods: total variation 4 per period
    m = compute_metrics(*history(np.zeros_like(t), t, tau), ("u", "v"))
    assert m["control_energy"] == pytest.approx(9.0 * 10.0 + 0.5 * 10.0, rel=1e-6)
    assert m["tau_total_variation"] == pytest.approx(40.0, rel=1e-6)


def test_position_error_includes_depth_only_when_heave_is_actuated():
    eta = np.array([[3.0, 4.0, 12.0, 0.0]])
    ref = np.zeros((1, 4))
    assert position_error(eta, ref, ("u", "v"))[0] == 5.0
    assert position_error(eta, ref, ("u", "v", "w"))[0] == 13.0
