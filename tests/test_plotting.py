"""Figures: paper style of the trajectory plots, content of the others, thinning of long runs."""

import dataclasses
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure

from auvsim import plotting
from auvsim.plotting import (
    FIGURES,
    MAX_POINTS,
    commanded_outputs,
    envelope_indices,
    plot_inputs,
    plot_states,
    plot_tracking_error,
    plot_trajectory_2d,
    plot_trajectory_3d,
    stride_indices,
)
from auvsim.scenario import load_scenario
from auvsim.simulator import simulate

RED, BLACK = (1.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0, 1.0)


@pytest.fixture(scope="module")
def circle():
    """Two seconds of the 2-D circle, (u, v) actuated."""
    return simulate(load_scenario("paper-circle-2d").with_settings(["duration=2"]))


@pytest.fixture(scope="module")
def helix():
    """Two seconds of the 3-D helix, (u, v, w) actuated, with a 40 N surge limit."""
    return simulate(load_scenario("paper-circle-3d").with_settings(["duration=2", "tau_max.u=40"]))


@pytest.fixture(scope="module")
def long_run(circle):
    """A synthetic 40,001-sample result (the length of a 400 s run at dt = 0.01 s)."""
    t = np.linspace(0.0, 400.0, 40001)
    eta = np.column_stack([10 * np.cos(0.05 * t) + np.exp(-t), 10 * np.sin(0.05 * t), 0 * t, 0.05 * t])
    ref = np.column_stack([10 * np.cos(0.05 * t), 10 * np.sin(0.05 * t), 0 * t, 0.05 * t + np.pi / 2])
    tau = np.zeros((t.size, 4))
    tau[:, 0] = np.sign(np.sin(40 * t))  # chattering: +-1 at a period far below the sample spacing of a plot
    tau[12345, 1] = 99.0  # one spike
    return dataclasses.replace(circle, t=t, eta=eta, nu=np.tile(eta[:, :1], 4) * 0.1, tau=tau, reference=ref)


def _style(line):
    return to_rgba(line.get_color()), line.get_linestyle(), line.get_linewidth()


def test_trajectory_2d_has_the_paper_style(circle):
    fig = plot_trajectory_2d(circle)
    assert isinstance(fig, Figure)
    (ax,) = fig.axes
    auv, desired = ax.get_lines()
    assert _style(auv) == (RED, "-", 2.0)
    color, linestyle, _ = _style(desired)
    assert color == BLACK and linestyle == "--"
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["AUV's trajectory", "Desired trajectory"]
    assert ax.get_xlabel() == "x [m]" and ax.get_ylabel() == "y [m]"
    assert ax.get_aspect() == 1.0
    assert ax.xaxis.get_gridlines()[0].get_visible()
    assert np.array_equal(auv.get_xdata(), circle.eta[:, 0]) and np.array_equal(auv.get_ydata(), circle.eta[:, 1])
    assert np.array_equal(desired.get_xdata(), 10 * np.cos(0.05 * circle.t))  # the preset's circle
    assert np.allclose(desired.get_ydata(), 10 * np.sin(0.05 * circle.t), rtol=0, atol=1e-12)


def test_trajectory_3d_has_the_paper_style_and_depth_down(helix):
    fig = plot_trajectory_3d(helix)
    (ax,) = fig.axes
    auv, desired = ax.get_lines()
    assert _style(auv) == (RED, "-", 2.0)
    assert _style(desired)[:2] == (BLACK, "--")
    assert (ax.get_xlabel(), ax.get_ylabel(), ax.get_zlabel()) == ("x [m]", "y [m]", "z [m]")
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["AUV's trajectory", "Desired trajectory"]
    assert ax.zaxis_inverted()
    x, y, z = desired.get_data_3d()
    assert np.allclose(z, 0.02 * helix.t, rtol=0, atol=1e-12)  # the helix dives at 0.02 m/s
    assert np.array_equal(auv.get_data_3d()[2], helix.eta[:, 2])


def test_tracking_error_is_the_commanded_position_error_on_a_log_scale(circle, helix):
    fig = plot_tracking_error(circle)
    assert len(fig.axes) == 2  # no heading error: yaw is not actuated
    top = fig.axes[0]
    assert top.get_yscale() == "log" and "[m]" in top.get_ylabel()
    expected = np.hypot(circle.eta[:, 0] - circle.reference[:, 0], circle.eta[:, 1] - circle.reference[:, 1])
    assert np.allclose(top.get_lines()[0].get_ydata(), expected, rtol=1e-14, atol=0)
    assert [t.get_text() for t in fig.axes[1].get_legend().get_texts()] == ["x - x_d", "y - y_d"]
    fig3 = plot_tracking_error(helix)
    e3 = np.linalg.norm(helix.eta[:, :3] - helix.reference[:, :3], axis=1)
    assert np.allclose(fig3.axes[0].get_lines()[0].get_ydata(), e3, rtol=1e-14, atol=0)
    assert len(fig3.axes[1].get_lines()) == 3


def test_tracking_error_shows_the_wrapped_heading_error_when_yaw_is_actuated(circle):
    with_yaw = dataclasses.replace(circle, scenario=circle.scenario.replace(actuated=("u", "v", "r")))
    fig = plot_tracking_error(with_yaw)
    assert len(fig.axes) == 3 and "[rad]" in fig.axes[2].get_ylabel()
    heading = fig.axes[2].get_lines()[0].get_ydata()
    assert np.all((heading >= -np.pi) & (heading < np.pi))
    # psi starts at 0 and psi_d at pi/2: the error is -pi/2.
    assert heading[0] == pytest.approx(-np.pi / 2)


def test_inputs_show_each_actuated_force_with_units_and_limits(helix):
    fig = plot_inputs(helix)
    assert [ax.get_ylabel() for ax in fig.axes] == ["surge force X [N]", "sway force Y [N]", "heave force Z [N]"]
    for k, ax in enumerate(fig.axes):
        assert np.array_equal(ax.get_lines()[0].get_ydata(), helix.tau[:, k])
    limits = sorted(line.get_ydata()[0] for line in fig.axes[0].get_lines()[1:])
    assert limits == [-40.0, 40.0]
    assert len(fig.axes[1].get_lines()) == 1  # no limit on sway
    assert fig.axes[-1].get_xlabel() == "time t [s]"


def test_states_show_all_eight_with_units_and_the_commanded_references(circle, helix):
    fig = plot_states(circle)
    assert len(fig.axes) == 8
    labels = [ax.get_ylabel() for ax in fig.axes]
    for unit in ("[m]", "[rad]", "[m/s]", "[rad/s]"):
        assert any(unit in label for label in labels)
    x_ax, z_ax = fig.axes[0], fig.axes[4]  # 4 x 2 grid: pose left, velocities right
    assert x_ax.get_ylabel() == "north x [m]" and fig.axes[1].get_ylabel() == "surge u [m/s]"
    auv, ref = x_ax.get_lines()
    assert ref.get_linestyle() == "--" and np.array_equal(ref.get_ydata(), circle.reference[:, 0])
    assert len(z_ax.get_lines()) == 1  # depth is not commanded with (u, v)
    assert len(plot_states(helix).axes[4].get_lines()) == 2
    assert np.array_equal(fig.axes[7].get_lines()[0].get_ydata(), circle.nu[:, 3])


def test_commanded_outputs():
    assert commanded_outputs(("u", "v")) == ("x", "y")
    assert commanded_outputs(("u", "v", "w")) == ("x", "y", "z")
    assert commanded_outputs(("u", "v", "w", "r")) == ("x", "y", "z", "psi")


def test_long_runs_are_thinned_but_keep_ends_and_peaks(long_run):
    t = long_run.t
    for name, make in FIGURES.items():
        fig = make(long_run)
        for ax in fig.axes:
            for line in ax.get_lines():
                n = len(line.get_xdata())
                assert n <= MAX_POINTS, name
                if n > 2 and name not in ("trajectory_2d.png", "trajectory_3d.png"):
                    assert line.get_xdata()[0] == t[0] and line.get_xdata()[-1] == t[-1], name
    inputs = plot_inputs(long_run)
    surge = inputs.axes[0].get_lines()[0].get_ydata()
    assert surge.min() == -1.0 and surge.max() == 1.0  # chattering amplitude survives
    assert inputs.axes[1].get_lines()[0].get_ydata().max() == 99.0  # and so does the spike
    path = plot_trajectory_2d(long_run).axes[0].get_lines()[0]
    assert path.get_xdata()[0] == long_run.eta[0, 0] and path.get_xdata()[-1] == long_run.eta[-1, 0]


def test_stride_indices():
    idx = stride_indices(40001, 4000)
    assert len(idx) == 4000 and idx[0] == 0 and idx[-1] == 40000 and np.all(np.diff(idx) > 0)
    assert np.array_equal(stride_indices(10, 4000), np.arange(10))


@settings(max_examples=60, deadline=None)
@given(
    y=st.lists(st.floats(allow_nan=True, allow_infinity=True, width=64), min_size=1, max_size=3000),
    max_points=st.integers(4, 400),
)
def test_envelope_indices_keep_ends_extremes_and_the_budget(y, max_points):
    y = np.array(y)
    idx = envelope_indices(y, max_points)
    assert len(idx) <= max(max_points, 1) and np.all(np.diff(idx) > 0)
    assert idx[0] == 0 and idx[-1] == y.size - 1
    finite = ~np.isnan(y)
    if finite.any():
        kept = y[idx][~np.isnan(y[idx])]
        assert kept.min() == y[finite].min() and kept.max() == y[finite].max()


def test_a_single_sample_result_still_plots(circle):
    one = dataclasses.replace(circle, t=circle.t[:1], eta=circle.eta[:1], nu=circle.nu[:1],
                              tau=circle.tau[:1], reference=circle.reference[:1], success=False)
    for name, make in FIGURES.items():
        fig = make(one)
        assert "(diverged)" in fig.texts[0].get_text(), name
        plotting.save_figure(fig, __import__("io").BytesIO())


def test_importing_the_cli_and_output_does_not_load_matplotlib_and_plotting_avoids_pyplot():
    code = (
        "import sys, auvsim.cli, auvsim.cli.simulate, auvsim.output, auvsim.progress\n"
        "print('matplotlib' in sys.modules)\n"
        "import auvsim.plotting\n"
        "print('matplotlib.pyplot' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]
