"""The ``simulate``, ``scenarios`` and ``show`` commands, and the progress bar they use."""

import io
import json
import threading

import numpy as np
import pytest

import auvsim.simulation.simulator
from auvsim.cli import EXIT_DIVERGED, EXIT_FIGURES, EXIT_OK, EXIT_USAGE, main
from auvsim.io.outdir import FIGURE_FILES
from auvsim.io.progress import ProgressBar, format_duration
from auvsim.simulation.scenario_file import load_scenario, scenario_presets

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

    monkeypatch.setattr(auvsim.simulation.simulator, "simulate", refuse)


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
    line = _one_line_error(capsys.readouterr().err)
    assert line == (f"auvsim: error: output directory {tmp_path} holds files auvsim did not write "
                    "('summary.json') (its summary.json is not an auvsim summary); choose another directory, "
                    "or pass --force to write auvsim's files beside them")
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]
    assert (tmp_path / "summary.json").read_text() == "precious"


def test_a_user_file_beside_earlier_results_makes_the_rerun_refused(tmp_path, capsys, monkeypatch):
    out = tmp_path / "o"
    argv = ["simulate", "paper-circle-2d", "--set", "duration=0.5", "--no-figures", "--quiet", "--out", str(out)]
    assert main(argv) == EXIT_OK
    (out / "notes.txt").write_text("mine")
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    monkeypatch.setattr(auvsim.simulation.simulator, "simulate", None)  # refused before simulating
    assert main(argv) == EXIT_USAGE
    line = _one_line_error(capsys.readouterr().err)
    assert "('notes.txt')" in line and "--force" in line and "force=True" not in line
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_force_overwrites_and_keeps_the_other_files(tmp_path, capsys):
    (tmp_path / "timeseries.csv").write_text("old")
    (tmp_path / "notes.txt").write_text("mine")
    code = main(["simulate", "paper-circle-2d", "--set", "duration=0.5", "--out", str(tmp_path), "--force",
                 "--no-figures"])
    assert code == EXIT_OK
    assert (tmp_path / "timeseries.csv").read_text().startswith("t,x,y,z,psi,")
    assert (tmp_path / "notes.txt").read_text() == "mine"


def test_help_and_readme_say_what_force_means(capsys):
    from pathlib import Path

    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--force also write into an output directory that holds files auvsim did not write" in text
    readme = (Path(__file__).parents[1] / "README.md").read_text()
    assert "`--force` also writes into a folder that holds other files" in " ".join(readme.split())


@pytest.mark.parametrize("out, fragment", [
    ("/proc/auvsim-x", "nothing can be written in /proc"),
    ("{tmp}/file/sub", "Not a directory"),
])
def test_an_output_directory_that_cannot_be_created_is_reported_before_the_run(out, fragment, tmp_path, capsys,
                                                                              no_simulation):
    (tmp_path / "file").write_text("x")
    out = out.format(tmp=tmp_path)
    assert main(["simulate", "paper-circle-2d", "--out", out]) == EXIT_USAGE
    line = _one_line_error(capsys.readouterr().err)
    assert line.startswith(f"auvsim: error: output directory {out} cannot be created or written") and fragment in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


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
    line = _one_line_error(capsys.readouterr().err)
    assert expected in line and "=True" not in line and "=False" not in line
    assert not (tmp_path / "o").exists()


def _bad_files(tmp_path):
    (tmp_path / "latin1.toml").write_bytes(b'name = "caf\xe9"\n')
    (tmp_path / "deep.toml").write_text("a = " + "[" * 5000 + "]" * 5000)
    (tmp_path / "deep-table.toml").write_text("a = " + "{b = " * 5000 + "1" + "}" * 5000)
    (tmp_path / "folder.toml").mkdir()
    return {
        "latin1.toml": "not UTF-8 text (byte 0xe9 at offset 11); TOML files must be UTF-8",
        "deep.toml": "invalid TOML: arrays or inline tables nested too deeply",
        "deep-table.toml": "invalid TOML: arrays or inline tables nested too deeply",
        "folder.toml": "is a directory, not a file",
        "/dev/null": "is not a regular file (a character device)",
    }


@pytest.mark.parametrize("command", ["simulate", "show", "analyze", "check", "sweep"])
def test_a_file_that_cannot_be_read_is_named_with_what_is_wrong(command, tmp_path, capsys, no_simulation):
    for name, what in _bad_files(tmp_path).items():
        path = name if name.startswith("/") else str(tmp_path / name)
        extra = {"simulate": ["--out", str(tmp_path / "o")], "sweep": ["--samples", "2", "--workers", "1",
                                                                       "--out", str(tmp_path / "o")]}
        assert main([command, path, *extra.get(command, [])]) == EXIT_USAGE, name
        assert _one_line_error(capsys.readouterr().err) == f"auvsim: error: {path}: {what}"
    assert not (tmp_path / "o").exists()


def test_a_scenario_naming_a_vehicle_file_beside_it_runs_from_another_folder(tmp_path, monkeypatch, capsys):
    """`auvsim simulate day1/circle5.toml` where circle5.toml says vehicle = "remus.toml"."""
    from auvsim import load_vehicle, vehicle_to_toml

    day1 = tmp_path / "day1"
    day1.mkdir()
    (day1 / "remus.toml").write_text(vehicle_to_toml(load_vehicle("vu2023-consistent").replace(name="remus")))
    assert main(["show", "paper-circle-2d", "--set", "duration=0.5", "--set", "name=circle5"]) == EXIT_OK
    text = capsys.readouterr().out.replace('vehicle = "vu2023"', 'vehicle = "remus.toml"')
    (day1 / "circle5.toml").write_text(text)
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", "day1/circle5.toml", "--no-figures", "--quiet", "--out", "o"]) == EXIT_OK
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    # The summary's TOML (and `show`'s) holds the vehicle inline: it loads back from any folder.
    far = tmp_path / "far"
    far.mkdir()
    (far / "again.toml").write_text(summary["scenario_toml"])
    assert main(["show", "day1/circle5.toml"]) == EXIT_OK
    (far / "shown.toml").write_text(capsys.readouterr().out)
    monkeypatch.chdir(far)
    assert load_scenario("again.toml") == load_scenario("shown.toml") == load_scenario(day1 / "circle5.toml")
    assert load_scenario("again.toml").vehicle.name == "remus"


# -- figures that cannot be drawn -----------------------------------------------------------------------
def test_a_figure_that_fails_is_named_and_exits_4_with_the_data_written(tmp_path, capsys, monkeypatch):
    import auvsim.io.plotting as plotting

    def broken(result, **kwargs):
        raise ValueError("cannot draw this")

    monkeypatch.setattr(plotting, "FIGURES", dict(plotting.FIGURES, **{"states.png": broken}))
    out = tmp_path / "o"
    code = main(["simulate", "paper-circle-2d", "--set", "duration=1", "--out", str(out), "--quiet"])
    err = capsys.readouterr().err.splitlines()
    assert code == EXIT_FIGURES
    assert err == ["auvsim: error: figure states.png could not be drawn: ValueError: cannot draw this",
                   f"auvsim: the data is written to {out}; 1 figure(s) missing (see {out / 'summary.json'})"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["figures"]["states.png"] == "failed: ValueError: cannot draw this"
    assert {p.name for p in out.iterdir()} == {"timeseries.csv", "summary.json", *FIGURE_FILES} - {"states.png"}


def test_a_diverged_run_with_a_failing_figure_exits_3_and_names_the_figure(tmp_path, capsys, monkeypatch):
    import auvsim.io.plotting as plotting

    def broken(result, **kwargs):
        raise ValueError("arange: cannot compute length")

    monkeypatch.setattr(plotting, "FIGURES", dict(plotting.FIGURES, **{"trajectory_3d.png": broken}))
    out = tmp_path / "o"
    code = main(["simulate", "paper-circle-2d", "--set", "controller.kp=1e9", "--out", str(out), "--quiet"])
    err = capsys.readouterr().err.splitlines()
    assert code == EXIT_DIVERGED  # the divergence is the headline; the failed figure is named too
    assert err[0] == "auvsim: error: figure trajectory_3d.png could not be drawn: ValueError: arange: cannot compute length"
    assert err[1].startswith("auvsim: run diverged: ") and len(err) == 2
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "diverged" and summary["figures"]["trajectory_3d.png"].startswith("failed: ")
    assert (out / "timeseries.csv").stat().st_size > 0 and not (out / "trajectory_3d.png").exists()


@pytest.mark.parametrize("setting, line", [
    ("x0=[1e308,0,0,0,0,0,0,0]", "x0.x = 1e+308 m is outside the simulator's envelope (|x| <= 1e+06): the run "
                                 "would count as diverged before it starts"),
    ("trajectory.radius=1e308", "trajectory (circle: center = [0.0, 0.0], radius = 1e+308, omega = 0.05, phase = "
                                "0.0, depth = 0.0): |x_d| is 1e+308 m at t = 0 s, beyond the simulator's envelope "
                                "(1e+06 m): the vehicle would diverge following it"),
])
def test_a_run_to_huge_values_is_refused_before_anything_is_written(setting, line, tmp_path, capsys, no_simulation):
    """Issue 14, item 8: these runs once reached 1e308 and failed in a figure. They are refused up front now;
    a history stops inside the envelope, and a figure that fails on extreme values costs nothing else
    (test_output.py::test_figures_of_huge_values_never_cost_the_data)."""
    out = tmp_path / "o"
    assert main(["simulate", "paper-circle-2d", "--set", setting, "--out", str(out), "--quiet"]) == EXIT_USAGE
    assert _one_line_error(capsys.readouterr().err) == f"auvsim: error: --set: {line}"
    assert not out.exists()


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
    from auvsim.simulation.scenario6 import load_scenario6, scenario6_presets

    assert names == scenario_presets() + scenario6_presets() and set(PRESETS) <= set(names)
    for line, name in zip(lines, names):
        load = load_scenario6 if name in scenario6_presets() else load_scenario
        assert load(name).description in line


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
