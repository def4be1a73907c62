"""write_results: the files, their content, the non-empty-directory rule and atomic writes."""

import dataclasses
import json
import math
import os
import signal
import struct

import numpy as np
import pytest

from auvsim import output, plotting
from auvsim.errors import ConfigError
from auvsim.output import FIGURE_FILES, SUMMARY_FILE, TIMESERIES_FILE, check_output_dir, write_results
from auvsim.scenario import load_scenario
from auvsim.simulator import simulate

ALL_FILES = {TIMESERIES_FILE, SUMMARY_FILE, *FIGURE_FILES}


@pytest.fixture(scope="module")
def result():
    """Two seconds of the paper's 2-D circle (201 samples)."""
    return simulate(load_scenario("paper-circle-2d").with_settings(["duration=2"]))


@pytest.fixture(scope="module")
def written(result, tmp_path_factory):
    """The directory of one full write_results call, and the paths it returned."""
    out = tmp_path_factory.mktemp("run") / "out"
    return out, write_results(result, out)


def _snapshot(directory):
    return {p.name: p.read_bytes() for p in sorted(directory.iterdir())}


def _png_size(data):
    """Width and height from the IHDR chunk of a PNG file."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def test_every_file_is_written_and_returned(written):
    out, paths = written
    assert {p.name for p in paths} == ALL_FILES
    assert {p.name for p in out.iterdir()} == ALL_FILES  # no temporary files left behind
    assert all(p.parent == out and p.stat().st_size > 0 for p in paths)


def test_csv_reads_back_to_the_result_bit_for_bit(written, result):
    out, _ = written
    text = (out / TIMESERIES_FILE).read_text()
    header = text.splitlines()[0].split(",")
    assert header == list(result.columns())
    assert header[:3] == ["t", "x", "y"] and "tau_X" in header and "psi_d" in header
    table = np.loadtxt(out / TIMESERIES_FILE, delimiter=",", skiprows=1)
    expected = np.column_stack(list(result.columns().values()))
    assert table.shape == (result.t.size, len(header))
    assert np.array_equal(table, expected)


def test_csv_keeps_non_finite_values(result, tmp_path):
    eta = result.eta.copy()
    eta[3, 0], eta[4, 1], eta[5, 2] = np.nan, np.inf, -np.inf
    bad = dataclasses.replace(result, eta=eta)
    write_results(bad, tmp_path, figures=False)
    table = np.loadtxt(tmp_path / TIMESERIES_FILE, delimiter=",", skiprows=1)
    assert np.isnan(table[3, 1]) and table[4, 2] == np.inf and table[5, 3] == -np.inf
    assert np.array_equal(table, np.column_stack(list(bad.columns().values())), equal_nan=True)


def test_summary_holds_status_metrics_and_a_reloadable_scenario(written, result, tmp_path):
    out, _ = written
    summary = json.loads((out / SUMMARY_FILE).read_text())
    assert summary["scenario"] == "paper-circle-2d"
    assert summary["success"] is True and summary["status"] == "ok"
    assert summary["message"] == result.message and summary["path"] == result.path
    assert summary["samples"] == 201 and summary["final_time"] == 2.0
    assert set(summary["metrics"]) == set(result.metrics)
    for key, value in result.metrics.items():
        assert summary["metrics"][key] == (value if math.isfinite(value) else None)
    assert summary["warnings"] == []
    assert set(summary["files"]) == ALL_FILES
    import auvsim

    assert summary["auvsim_version"] == auvsim.__version__
    toml_file = tmp_path / "scenario.toml"
    toml_file.write_text(summary["scenario_toml"])
    reloaded = load_scenario(toml_file)
    assert reloaded == result.scenario and reloaded.duration == 2.0


def test_summary_writes_nan_and_inf_metrics_as_null(result, tmp_path):
    odd = dataclasses.replace(result, metrics={"a": math.nan, "b": math.inf, "c": 1.5})
    write_results(odd, tmp_path, figures=False)
    text = (tmp_path / SUMMARY_FILE).read_text()
    assert "NaN" not in text and "Infinity" not in text
    assert json.loads(text)["metrics"] == {"a": None, "b": None, "c": 1.5}


def test_summary_lists_the_scenario_warnings(result, tmp_path):
    helix_uv = load_scenario("paper-circle-3d").replace(actuated=("u", "v"))
    write_results(dataclasses.replace(result, scenario=helix_uv), tmp_path, figures=False)
    warnings = json.loads((tmp_path / SUMMARY_FILE).read_text())["warnings"]
    assert len(warnings) == 1 and "depth" in warnings[0]


def test_callable_controller_has_no_toml_but_the_summary_is_written(result, tmp_path):
    scenario = result.scenario.replace(controller=lambda t, eta, nu, ref: np.zeros(2))
    write_results(dataclasses.replace(result, scenario=scenario), tmp_path, figures=False)
    summary = json.loads((tmp_path / SUMMARY_FILE).read_text())
    assert summary["scenario_toml"] is None
    assert "callable" in summary["scenario_toml_error"]


def test_figures_are_pngs_of_sensible_size(written):
    out, _ = written
    sizes = {name: _png_size((out / name).read_bytes()) for name in FIGURE_FILES}
    assert sizes["trajectory_2d.png"] == (600, 600)  # 6 x 6 inches at 100 dpi
    for name, (width, height) in sizes.items():
        assert 400 <= width <= 1500 and 300 <= height <= 1500, name
        assert (out / name).stat().st_size > 10_000, name


def test_figure_files_match_the_plotting_registry():
    assert FIGURE_FILES == tuple(plotting.FIGURES)


def test_no_figures_writes_only_the_data(result, tmp_path):
    paths = write_results(result, tmp_path / "new" / "dir", figures=False)
    assert [p.name for p in paths] == [TIMESERIES_FILE, SUMMARY_FILE]
    assert {p.name for p in (tmp_path / "new" / "dir").iterdir()} == {TIMESERIES_FILE, SUMMARY_FILE}


def test_refuses_a_non_empty_directory_and_leaves_it_alone(result, tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    (tmp_path / TIMESERIES_FILE).write_text("old")
    before = _snapshot(tmp_path)
    with pytest.raises(ConfigError, match="--force") as info:
        write_results(result, tmp_path)
    assert info.value.field == "out"
    assert _snapshot(tmp_path) == before


def test_refuses_a_file_as_output_directory(result, tmp_path):
    target = tmp_path / "file"
    target.write_text("x")
    with pytest.raises(ConfigError, match="not a directory"):
        check_output_dir(target, force=True)
    with pytest.raises(ConfigError, match="not a directory"):
        write_results(result, target, force=True)


def test_empty_or_missing_directory_is_accepted(tmp_path):
    assert check_output_dir(tmp_path) == tmp_path
    assert check_output_dir(tmp_path / "missing") == tmp_path / "missing"
    assert not (tmp_path / "missing").exists()  # checking creates nothing


def test_force_overwrites_and_keeps_other_files(result, tmp_path):
    (tmp_path / TIMESERIES_FILE).write_text("old")
    (tmp_path / "notes.txt").write_text("mine")
    write_results(result, tmp_path, force=True, figures=False)
    assert (tmp_path / TIMESERIES_FILE).read_text().startswith("t,x,y,z,psi,")
    assert (tmp_path / "notes.txt").read_text() == "mine"


def test_force_without_figures_removes_stale_figures(result, tmp_path):
    (tmp_path / "states.png").write_bytes(b"stale")
    write_results(result, tmp_path, force=True, figures=False)
    assert not (tmp_path / "states.png").exists()


def _need_fork():
    if not output.FigureProcess.available():
        pytest.skip("no forked figure process here (no fork, one CPU, or other threads running)")


def test_figures_drawn_in_a_child_process_are_the_same_files(result, written, tmp_path):
    _need_fork()
    write_results(result, tmp_path, parallel=True)
    assert _snapshot(tmp_path) == _snapshot(written[0])


@pytest.mark.parametrize("parallel", [False, True])
def test_a_failing_figure_changes_nothing(parallel, result, written, tmp_path, monkeypatch):
    if parallel:
        _need_fork()
    out = tmp_path / "out"
    out.mkdir()
    for name, data in _snapshot(written[0]).items():
        (out / name).write_bytes(data)
    before = _snapshot(out)

    def broken(res, **kwargs):
        raise RuntimeError("figure failed")

    # The fourth figure fails, after three have been rendered to temporary files.
    figures = dict(plotting.FIGURES, **{FIGURE_FILES[3]: broken})
    monkeypatch.setattr(plotting, "FIGURES", figures)
    changed = dataclasses.replace(result, message="a different run")
    with pytest.raises(RuntimeError, match="figure failed"):
        write_results(changed, out, force=True, parallel=parallel)
    assert _snapshot(out) == before  # same files, same bytes, no temporary files


def _half_written_png(fig, fh, **kwargs):
    fh.write(b"\x89PNG partial")
    raise OSError("disk full")


def _broken_csv(res):
    raise ValueError("bad column")


def _crash(res, **kwargs):
    os._exit(3)  # only ever runs in the forked helper


#: How to break a write: module, attribute, replacement (a function of the original), error, message.
FAILURES = {
    "save": (plotting, "save_figure", lambda original: _half_written_png, OSError, "disk full"),
    "csv": (output, "timeseries_csv", lambda original: _broken_csv, ValueError, "bad column"),
    "crash": (plotting, "FIGURES", lambda original: dict(original, **{FIGURE_FILES[0]: _crash}),
              RuntimeError, "exit code 3"),
}


@pytest.mark.parametrize("failure, parallel", [("save", False), ("save", True), ("csv", False),
                                               ("csv", True), ("crash", True)])
def test_a_failure_anywhere_leaves_no_file_behind(failure, parallel, result, tmp_path, monkeypatch):
    if parallel:
        _need_fork()
    module, name, replace, error, message = FAILURES[failure]
    monkeypatch.setattr(module, name, replace(getattr(module, name)))
    with pytest.raises(error, match=message):
        write_results(result, tmp_path, parallel=parallel)
    assert list(tmp_path.iterdir()) == []


def test_a_figure_process_started_early_draws_the_same_files(result, written, tmp_path):
    _need_fork()
    with output.FigureProcess(result.scenario) as helper:
        write_results(result, tmp_path, parallel=helper)
    assert _snapshot(tmp_path) == _snapshot(written[0])
    assert helper._process.exitcode == 0


def test_an_unused_figure_process_is_stopped_at_once(result):
    _need_fork()
    with output.FigureProcess(result.scenario) as helper:
        pass
    assert helper._process.exitcode == -signal.SIGTERM  # stopped, not waited for


def test_a_figure_process_only_draws_its_own_scenario(result, tmp_path):
    _need_fork()
    with output.FigureProcess(result.scenario.replace(duration=3.0)) as helper:
        with pytest.raises(ConfigError, match="scenario"):
            write_results(result, tmp_path, parallel=helper)
    assert list(tmp_path.iterdir()) == []

