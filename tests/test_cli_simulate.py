"""The ``simulate``, ``scenarios`` and ``show`` commands, and the progress bar they use."""

import io
import json
import threading

import numpy as np
import pytest

import auvsim.simulator
from auvsim.cli import EXIT_DIVERGED, EXIT_OK, EXIT_USAGE, main
from auvsim.output import FIGURE_FILES
from auvsim.progress import ProgressBar, format_duration
from auvsim.scenario import load_scenario, scenario_presets

PRESETS = ("lqr-circle", "lqr-line", "paper-circle-2d", "paper-circle-2d-disturbed", "paper-circle-3d")


def _one_line_error(err):
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("auvsim: error: "), err
    return lines[0]


@pytest.fixture
def no_simulation(monkeypatch):
    """Make any attempt to simulate fail loudly."""
    def refuse(*args, **kwargs):
        raise AssertionError("simulate must not be called")

    monkeypatch.setattr(auvsim.simulator, "simulate", refuse)


# -- simulate ----------------------------------------------------------------------------------
def test_short_run_writes_everything_and_prints_the_metrics(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["simulate", "paper-circle-2d", "--set", "duration=2", "--out", str(out)])
    stdout, stderr = capsys.readouterr()
    assert code == EXIT_OK and stderr == ""
    assert {p.name for p in out.iterdir()} == {"timeseries.csv", "summary.json", *FIGURE_FILES}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success"] is True
    assert stdout.startswith("paper-circle-2d: ok (")
    for label in ("final position error", "RMSE position", "steady RMSE position", "settling time",
                  "control energy"):
        assert label in stdout
    assert f"{summary['metrics']['rmse_position']:.4g} m" in stdout
    assert f"{summary['metrics']['control_energy']:.4g} N^2 s" in stdout
    assert f"results: {out} (7 files)" in stdout
    table = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    assert table.shape[0] == 201 and table[-1, 0] == 2.0


def test_default_output_directory_is_results_slash_name(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", "paper-circle-2d", "--set", "duration=0.5", "--no-figures", "--quiet"]) == EXIT_OK
    assert capsys.readouterr().out == ""  # --quiet
    assert sorted(p.name for p in (tmp_path / "results" / "paper-circle-2d").iterdir()) == [
        "summary.json", "timeseries.csv"]


def test_a_toml_path_runs_too(tmp_path, capsys):
    path = tmp_path / "mine.toml"
    main(["show", "paper-circle-2d", "--set", "name=mine", "--set", "duration=0.5"])
    path.write_text(capsys.readouterr().out)
    assert main(["simulate", str(path), "--no-figures", "--out", str(tmp_path / "o")]) == EXIT_OK
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["scenario"] == "mine"


def test_non_empty_output_directory_is_refused_before_simulating(tmp_path, capsys, no_simulation):
    (tmp_path / "summary.json").write_text("precious")
    code = main(["simulate", "paper-circle-2d", "--out", str(tmp_path)])
    assert code == EXIT_USAGE
    assert "--force" in _one_line_error(capsys.readouterr().err)
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]
    assert (tmp_path / "summary.json").read_text() == "precious"


def test_force_overwrites(tmp_path, capsys):
    (tmp_path / "timeseries.csv").write_text("old")
    code = main(["simulate", "paper-circle-2d", "--set", "duration=0.5", "--out", str(tmp_path), "--force",
                 "--no-figures"])
    assert code == EXIT_OK
    assert (tmp_path / "timeseries.csv").read_text().startswith("t,x,y,z,psi,")


@pytest.mark.parametrize(
    "argv, expected",
    [
        (["simulate", "paper-circle-2x"], "did you mean 'paper-circle-2d'?"),
        (["simulate", "paper-circle-2d", "--set", "durration=5"], "did you mean 'duration'?"),
        (["simulate", "paper-circle-2d", "--set", "controller.kq=5"], "kq"),
        (["simulate", "paper-circle-2d", "--set", "dt=0"], "dt must be > 0"),
        (["simulate", "paper-circle-2d", "--set", "dt=-0.01"], "dt must be > 0"),
        (["simulate", "paper-circle-2d", "--set", "duration=1", "--set", "dt=2"], "must not exceed duration"),
        (["simulate", "paper-circle-2d", "--set", 'actuated=["u", "q"]'], "unknown DOF 'q'"),
        (["simulate", "paper-circle-2d", "--set", "duration"], "key=value"),
        (["simulate", "missing/scenario.toml"], "no such file"),
        (["show", "paper-circle-3x"], "did you mean 'paper-circle-3d'?"),
    ],
)
def test_bad_input_exits_2_with_one_line(argv, expected, tmp_path, capsys, no_simulation):
    code = main(argv + (["--out", str(tmp_path / "o")] if argv[0] == "simulate" else []))
    assert code == EXIT_USAGE
    assert expected in _one_line_error(capsys.readouterr().err)
    assert not (tmp_path / "o").exists()


def test_a_diverging_run_exits_3_and_writes_partial_results(tmp_path, capsys):
    out = tmp_path / "div"
    code = main(["simulate", "paper-circle-2d", "--set", "controller.kp=1e9", "--out", str(out)])
    stdout, stderr = capsys.readouterr()
    assert code == EXIT_DIVERGED
    assert "diverged" in stderr and str(out) in stderr
    assert ": diverged (" in stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success"] is False and summary["status"] == "diverged"
    assert "diverged at t = " in summary["message"]
    table = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1, ndmin=2)
    assert 1 <= table.shape[0] < 101 and table[0, 1] == 11.0  # stopped early; starts at x0
    assert all((out / name).stat().st_size > 0 for name in FIGURE_FILES)


def test_scenario_warnings_go_to_stderr(tmp_path, capsys):
    code = main(["simulate", "paper-circle-3d", "--set", 'actuated=["u", "v"]', "--set", "duration=0.2",
                 "--out", str(tmp_path), "--force", "--no-figures", "--quiet"])
    assert code == EXIT_OK
    err = capsys.readouterr().err
    assert err.startswith("auvsim: warning: ") and "depth cannot be commanded" in err


# -- scenarios and show ------------------------------------------------------------------------
def test_scenarios_lists_the_presets_with_descriptions(capsys):
    assert main(["scenarios"]) == EXIT_OK
    lines = capsys.readouterr().out.splitlines()
    names = [line.split()[0] for line in lines]
    assert names == scenario_presets() and set(PRESETS) <= set(names)
    for line, name in zip(lines, names):
        assert load_scenario(name).description in line


@pytest.mark.parametrize("name", scenario_presets())
def test_show_round_trips_through_load_scenario(name, tmp_path, capsys):
    assert main(["show", name]) == EXIT_OK
    path = tmp_path / "s.toml"
    path.write_text(capsys.readouterr().out)
    assert load_scenario(path) == load_scenario(name)


def test_show_applies_settings(tmp_path, capsys):
    settings = ["duration=7", "controller.kp=2.5", "x0.psi=0.1", "tau_max.u=50"]
    assert main(["show", "paper-circle-3d"] + [a for s in settings for a in ("--set", s)]) == EXIT_OK
    path = tmp_path / "s.toml"
    path.write_text(capsys.readouterr().out)
    shown = load_scenario(path)
    assert shown == load_scenario("paper-circle-3d").with_settings(settings)
    assert shown.duration == 7.0 and shown.controller.kp == 2.5 and shown.x0[3] == 0.1
    assert shown.tau_max == (50.0, np.inf, np.inf, np.inf)


# -- progress bar -------------------------------------------------------------------------------
class _Terminal(io.StringIO):
    def isatty(self):
        return True


class _Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_progress_bar_waits_a_second_then_shows_percentage_rate_and_eta():
    term, clock = _Terminal(), _Clock()
    bar = ProgressBar(400.0, unit="s", stream=term, use_tqdm=False, clock=clock)
    clock.now += 0.5
    bar(0.1)
    assert term.getvalue() == ""  # not before 1 s
    clock.now += 1.5  # 2 s in, 25 % done: 50 simulated s per s, 6 s to go
    bar(0.25)
    text = term.getvalue()
    assert text.startswith("\r") and " 25% |" in text and "50 s/s" in text and "ETA 0:06" in text
    clock.now += 0.05
    bar(0.3)
    assert term.getvalue() == text  # at most ten redraws a second
    clock.now += 0.1
    bar(0.5)
    assert " 50% |" in term.getvalue().split("\r")[-1]
    bar.close()
    assert term.getvalue().endswith("\r" + " " * len(term.getvalue().split("\r")[-2]) + "\r")
    bar(0.9)  # closed: silent
    assert term.getvalue().endswith("\r")


def test_progress_bar_is_silent_off_a_terminal_or_when_disabled():
    for stream, enabled in ((io.StringIO(), True), (_Terminal(), False)):
        clock = _Clock()
        with ProgressBar(10.0, stream=stream, enabled=enabled, use_tqdm=False, clock=clock) as bar:
            clock.now += 5
            bar(0.5)
        assert stream.getvalue() == ""


def test_progress_bar_that_never_drew_clears_nothing():
    term = _Terminal()
    with ProgressBar(10.0, stream=term, use_tqdm=False) as bar:
        bar(1.0)  # finished within the first second
    assert term.getvalue() == ""


def test_progress_bar_with_tqdm():
    pytest.importorskip("tqdm")
    term, threads = _Terminal(), threading.active_count()
    with ProgressBar(10.0, unit="s", stream=term, delay=0.0, interval=0.0, use_tqdm=True) as bar:
        for k in range(1, 5):
            bar(k / 4)
    assert "100%" in term.getvalue() and "s/s" in term.getvalue()
    assert threading.active_count() == threads  # no tqdm monitor thread left: it would block forking
    quiet = io.StringIO()
    with ProgressBar(10.0, stream=quiet, delay=0.0, use_tqdm=True) as bar:
        bar(0.5)
    assert quiet.getvalue() == ""


def test_progress_bar_rejects_a_bad_total():
    with pytest.raises(ValueError, match="total"):
        ProgressBar(0.0)


def test_format_duration():
    assert [format_duration(s) for s in (0, 59.4, 61, 3725, float("nan"), -1)] == [
        "0:00", "0:59", "1:01", "1:02:05", "?", "?"]
