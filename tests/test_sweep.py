"""Sweeps: distributions, draws, sample scenarios, the resumable store, Dask engines, the CLI."""

import json
import math
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pd = pytest.importorskip("pandas")  # the sweep needs the "dask" extra: pandas, pyarrow, distributed
pytest.importorskip("pyarrow")
pytest.importorskip("distributed")

from auvsim import load_scenario, scenario_to_toml, simulate  # noqa: E402
from auvsim.cli import main  # noqa: E402
from auvsim.cli.sweep import SampleProgress  # noqa: E402
from auvsim.core.errors import ConfigError  # noqa: E402
from auvsim.sweep import Distribution, Study, Variation, load_study, run_sweep, sample_seed  # noqa: E402
from auvsim.sweep.driver import plan_chunks  # noqa: E402
from auvsim.sweep.store import completed_samples  # noqa: E402
from profiles import examples  # noqa: E402


#: The paper's circle, 2 s long (200 RK4 steps), so that a sample is quick on either execution path.
SHORT = load_scenario("paper-circle-2d").with_settings({"duration": 2.0})
VARY = ("m=uniform:-10%:10%", "X_u=normal:0%:5%", "x0.psi=uniform:-0.2:0.2")
N, SEED = 12, 11


def make_study(vary=VARY, samples=N, seed=SEED, scenario=SHORT):
    return Study(scenario, vary, samples, seed)


def read_rows(directory):
    return pd.read_parquet(Path(directory) / "samples.parquet"), pd.read_parquet(Path(directory) / "paths.parquet")


def assert_same_results(dir_a, dir_b):
    """Bit-identical samples (NaN == NaN) and paths.

    Bit for bit, not to a tolerance: both sides run the same code on this machine, and a sweep's
    rows not depending on its workers, chunks or resumptions is a promise (docs/sweeps.md).
    """
    (a, pa_), (b, pb) = read_rows(dir_a), read_rows(dir_b)
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    assert list(pa_.columns) == list(pb.columns) and pa_["sample"].tolist() == pb["sample"].tolist()
    for column in ("t", "x", "y", "position_error"):
        for u, v in zip(pa_[column], pb[column]):
            np.testing.assert_array_equal(u, v)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The standard study, run once in-process with one sample per chunk."""
    out = tmp_path_factory.mktemp("reference")
    outcome = run_sweep(make_study(), out, workers=1, chunk_size=1, figures=False)
    return out, outcome


# -- distributions --------------------------------------------------------------------------------------
@pytest.mark.parametrize("text, expected", [
    ("uniform:-10%:10%", ("uniform", -10.0, 10.0, True)),
    ("normal:0%:5%", ("normal", 0.0, 5.0, True)),
    ("uniform:15:22.5", ("uniform", 15.0, 22.5, False)),
    (" normal : -1e-3 : 2 ", ("normal", -0.001, 2.0, False)),
    ("uniform:3:3", ("uniform", 3.0, 3.0, False)),
])
def test_distribution_parse(text, expected):
    d = Distribution.parse(text)
    assert (d.kind, d.a, d.b, d.relative) == expected


@pytest.mark.parametrize("text, match", [
    ("uniform:1", "need 3"),
    ("uniform:1:2:3", "need 3"),
    ("unifrom:0:1", "did you mean 'uniform'"),
    ("uniform:a:1", "LOW 'a' is not a number"),
    ("uniform:-10%:10", "both parameters as percentages or neither"),
    ("uniform:2:1", "must not exceed HIGH"),
    ("normal:0:-1", "STD must be >= 0"),
    ("uniform:nan:1", "must be finite"),
    ("uniform:0%:inf%", "must be finite"),
])
def test_malformed_distribution_names_the_variable(text, match):
    with pytest.raises(ConfigError, match=match) as info:
        Variation.parse(f"m={text}")
    assert info.value.field == "vary.m" and "malformed distribution" in str(info.value)


@settings(max_examples=examples(100), deadline=None)
@given(kind=st.sampled_from(["uniform", "normal"]), relative=st.booleans(),
       a=st.floats(-1e6, 1e6), b=st.floats(0, 1e6))
def test_distribution_text_round_trips(kind, relative, a, b):
    d = Distribution(kind, a, a + b if kind == "uniform" else b, relative)
    assert Distribution.parse(str(d)) == d


# -- draws and seeds --------------------------------------------------------------------------------------
@settings(max_examples=examples(100), deadline=None)
@given(seed=st.integers(0, 2**32), index=st.integers(0, 10**6))
def test_draws_follow_the_issue_formulas_in_vary_order(seed, index):
    """m = m_nom (1 + U(-0.1, 0.1)), then X_u = X_u_nom (1 + N(0, 0.05^2)), from default_rng([S, i])."""
    study = make_study(vary=VARY[:2], seed=seed)
    rng = np.random.default_rng([seed, index])
    m = SHORT.vehicle.m * (1.0 + rng.uniform(-0.1, 0.1))
    x_u = SHORT.vehicle.X_u * (1.0 + rng.normal(0.0, 0.05))
    assert study.draws(index) == {"m": m, "X_u": x_u}
    assert SHORT.vehicle.m * 0.9 <= m <= SHORT.vehicle.m * 1.1


def test_sample_seeds_are_distinct_63_bit_integers():
    seeds = [sample_seed(SEED, i) for i in range(2000)]
    assert len(set(seeds)) == 2000 and all(0 <= s < 2**63 for s in seeds)
    word = np.random.SeedSequence([SEED, 5]).generate_state(1, np.uint64)[0]
    assert seeds[5] == int(word) // 2
    assert sample_seed(SEED + 1, 5) != seeds[5]


def test_plan_chunks_covers_each_index_once():
    assert plan_chunks([7, 1, 2, 9, 3], 2) == [[1, 2], [3, 7], [9]]


# -- sample scenarios ----------------------------------------------------------------------------------------
def test_vehicle_parameter_perturbs_the_plant_not_the_controller_model():
    study = make_study()
    s = study.sample_scenario(4)
    draws = study.draws(4)
    assert s.vehicle.m == draws["m"] != SHORT.vehicle.m and s.vehicle.X_u == draws["X_u"]
    assert s.vehicle.replace(m=SHORT.vehicle.m, X_u=SHORT.vehicle.X_u) == SHORT.vehicle
    assert s.model_vehicle() == SHORT.model_vehicle()
    assert s.x0[3] == draws["x0.psi"] and s.seed == sample_seed(SEED, 4)


def test_controller_keeps_its_scaled_model():
    nominal = load_scenario("paper-circle-2d-disturbed").with_settings({"duration": 2.0})
    s = Study(nominal, ["vehicle.m=uniform:-10%:10%"], 3, 0).sample_scenario(1)
    assert s.vehicle.m != nominal.vehicle.m
    assert s.model_vehicle() == nominal.model_vehicle() and s.model_vehicle().m == 0.8 * nominal.vehicle.m


def test_scenario_keys_and_vector_entries():
    nominal = SHORT.with_settings(["current=constant", "disturbance=sinusoid"])
    vary = ["current.speed=uniform:0.1:0.3", "disturbance.amplitude[1]=uniform:-50%:50%",
            "disturbance.amplitude[3]=uniform:5:6", "controller.kp=normal:2:0.1", "tau_max.u=uniform:50:60"]
    study = Study(nominal, vary, 4, 3)
    d = study.draws(2)
    s = study.sample_scenario(2)
    assert s.current.speed == d["current.speed"] and 0.1 <= s.current.speed <= 0.3
    assert s.disturbance.amplitude == (2.0, d["disturbance.amplitude[1]"], 2.0, d["disturbance.amplitude[3]"])
    assert 1.0 <= d["disturbance.amplitude[1]"] <= 3.0
    assert s.controller.kp == d["controller.kp"] and s.tau_max[0] == d["tau_max.u"]
    assert s.vehicle == nominal.vehicle and s.controller_vehicle is None


@pytest.mark.parametrize("vary, match", [
    (["X_uuu=uniform:0:1"], "unknown name 'X_uuu' \\(did you mean 'X_uu'\\?\\)"),
    (["contoller.kp=uniform:0:1"], "did you mean 'controller.kp'"),
    (["current.speed=uniform:0:1"], "current has no numeric fields"),
    (["tau_max.u=uniform:-10%:10%"], "tau_max.u: a relative .* needs a finite nominal value"),
    (["Ixx=normal:0%:1%"], "Ixx is unset"),
    (["m=uniform:1:2", "vehicle.m=uniform:1:2"], "vary.m: varied more than once"),
])
def test_bad_variations(vary, match):
    with pytest.raises(ConfigError, match=match):
        make_study(vary=vary)


@pytest.mark.parametrize("kwargs, match", [
    ({"samples": 0}, "samples must be >= 1"),
    ({"samples": 2.5}, "samples must be an integer"),
    ({"seed": -1}, "seed must be >= 0"),
])
def test_bad_counts(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        make_study(**kwargs)


def test_identity_round_trip_rebuilds_the_same_samples():
    study = make_study()
    again = Study.from_identity(json.loads(json.dumps(study.identity())))
    assert again.fingerprint() == study.fingerprint()
    assert all(again.sample_scenario(i) == study.sample_scenario(i) for i in (0, 7))
    assert make_study(samples=N + 1).fingerprint() != study.fingerprint()


# -- running --------------------------------------------------------------------------------------------------
def test_rows_are_the_direct_simulations(reference):
    out, outcome = reference
    samples, paths = read_rows(out)
    study = make_study()
    assert list(samples.columns[:5]) == ["sample", "seed", "m", "X_u", "x0.psi"]
    assert list(samples.columns[-2:]) == ["status", "message"]
    assert samples["sample"].tolist() == list(range(N)) and (samples["status"] == "ok").all()
    for i in (0, 9):
        row = samples.iloc[i]
        direct = simulate(study.sample_scenario(i))
        assert row["seed"] == sample_seed(SEED, i) and row["m"] == study.draws(i)["m"]
        for name, value in direct.metrics.items():
            assert row[name] == value or (math.isnan(value) and math.isnan(row[name]))
        assert row["message"] == direct.message
    assert paths["t"].iloc[0][0] == 0 and paths["t"].iloc[0][-1] == pytest.approx(2.0)
    assert all(p[0] == 11.0 for p in paths["x"])  # x0 = 11 m for every sample
    assert outcome.computed == N and outcome.reused == 0


def test_summary_quantiles_and_counts(reference):
    out, outcome = reference
    samples, _ = read_rows(out)
    summary = json.loads((out / "summary.json").read_text())
    assert summary == outcome.summary
    assert summary["samples"] == N and summary["failures"] == 0 and summary["status"]["ok"] == N
    rmse = summary["metrics"]["rmse_position"]
    assert [rmse["q05"], rmse["q50"], rmse["q95"]] == pytest.approx(
        np.percentile(samples["rmse_position"], [5, 50, 95]), rel=1e-12)
    assert rmse["n"] == N and summary["vary"] == list(VARY)


def test_rows_do_not_depend_on_workers_or_chunk_size(reference, tmp_path):
    """Two local Dask worker processes and chunks of 5 give the rows of one process and chunks of 1."""
    run_sweep(make_study(), tmp_path, workers=2, chunk_size=5, figures=False)
    assert_same_results(reference[0], tmp_path)
    assert len(list((tmp_path / "parts").glob("part-*.parquet"))) == 3


class _Interrupt:
    """A progress callback that raises KeyboardInterrupt once ``after`` samples are saved."""

    def __init__(self, after):
        self.after, self.calls = after, []

    def __call__(self, done, total):
        self.calls.append(done)
        if done >= self.after:
            raise KeyboardInterrupt


def test_interrupted_sweep_resumes_with_another_chunk_size(reference, tmp_path):
    with pytest.raises(KeyboardInterrupt):
        run_sweep(make_study(), tmp_path, workers=1, chunk_size=3, figures=False, progress=_Interrupt(6))
    assert completed_samples(tmp_path) == set(range(6))
    assert not (tmp_path / "samples.parquet").exists()
    before = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "parts").iterdir()}
    calls = []
    outcome = run_sweep(make_study(), tmp_path, workers=1, chunk_size=4, figures=False,
                        progress=lambda done, total: calls.append(done))
    assert calls == [6, 10, 12] and (outcome.computed, outcome.reused) == (6, 6)
    assert all((tmp_path / "parts" / n).stat().st_mtime_ns == t for n, t in before.items())
    assert_same_results(reference[0], tmp_path)
    assert outcome.samples["sample"].is_unique and len(outcome.samples) == N


def test_complete_sweep_rerun_computes_nothing(reference):
    out, _ = reference
    outcome = run_sweep(make_study(), out, workers=1, figures=False)
    assert (outcome.computed, outcome.reused) == (0, N)


def test_killed_process_resumes(tmp_path, capsys):
    """SIGKILL the CLI after its first committed chunk; rerunning the command ends with the uninterrupted rows."""
    def command(samples, chunk):
        return [sys.executable, "-m", "auvsim", "sweep", "paper-circle-2d", "--set", "duration=0.5",
                "--samples", str(samples), "--seed", "3", *[a for v in VARY for a in ("--vary", v)],
                "--out", str(tmp_path / "killed"), "--workers", "1", "--chunk-size", str(chunk),
                "--no-figures", "--quiet"]

    proc = subprocess.Popen(command(60, 2), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while not completed_samples(tmp_path / "killed") and time.monotonic() < deadline:
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    kept = completed_samples(tmp_path / "killed")
    assert 0 < len(kept) < 60 and len(kept) % 2 == 0  # whole chunks only
    assert not (tmp_path / "killed" / "samples.parquet").exists()
    assert main(command(60, 25)[3:]) == 0  # the same command, resumed (in this process: faster)
    study = make_study(samples=60, seed=3, scenario=SHORT.with_settings({"duration": 0.5}))
    run_sweep(study, tmp_path / "whole", workers=1, chunk_size=60, figures=False)
    assert_same_results(tmp_path / "whole", tmp_path / "killed")
    assert main(command(61, 25)[3:]) == 2
    assert "holds a different sweep (changed: samples)" in capsys.readouterr().err


def test_diverged_samples_are_rows(tmp_path):
    study = make_study(vary=["x0.u=uniform:0:1000"], samples=10, seed=3)
    outcome = run_sweep(study, tmp_path, workers=1, figures=False)
    rows = outcome.samples
    assert len(rows) == 10 and set(rows["status"]) == {"ok", "diverged"}
    fast = rows["x0.u"] >= 500  # |u| = 500 m/s leaves the envelope in one step
    assert (rows.loc[fast, "status"] == "diverged").all()
    assert (rows.loc[rows["x0.u"] <= 100, "status"] == "ok").all()
    assert rows.loc[rows["status"] == "diverged", "message"].str.contains("diverged at t = ").all()
    summary = outcome.summary
    assert summary["failures"] == (rows["status"] != "ok").sum() == summary["status"]["diverged"]
    assert summary["metrics"]["rmse_position"]["n"] == (rows["status"] == "ok").sum()


def test_invalid_draws_are_error_rows(tmp_path):
    study = make_study(vary=["m=uniform:-20:20"], samples=8, seed=4)
    rows = run_sweep(study, tmp_path, workers=1, figures=False).samples
    bad = rows["m"] <= 0
    assert 0 < bad.sum() < 8
    assert (rows.loc[bad, "status"] == "error").all() and (rows.loc[~bad, "status"] == "ok").all()
    assert rows.loc[bad, "message"].str.contains("m must be > 0").all()
    assert rows.loc[bad, "rmse_position"].isna().all() and rows.loc[~bad, "rmse_position"].notna().all()


def test_directory_rules(tmp_path):
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    with pytest.raises(ConfigError, match="not empty and holds no sweep"):
        run_sweep(make_study(samples=2), tmp_path / "other", workers=1, figures=False)
    (tmp_path / "file").write_text("")
    with pytest.raises(ConfigError, match="exists and is not a directory"):
        run_sweep(make_study(samples=2), tmp_path / "file", workers=1, figures=False)
    run_sweep(make_study(samples=2), tmp_path / "s", workers=1, figures=False)
    with pytest.raises(ConfigError, match="different sweep \\(changed: vary, seed\\).*--fresh"):
        run_sweep(make_study(vary=VARY[:1], samples=2, seed=1), tmp_path / "s", workers=1, figures=False)
    outcome = run_sweep(make_study(vary=VARY[:1], samples=3, seed=1), tmp_path / "s", workers=1,
                        figures=False, fresh=True)
    assert outcome.computed == 3 and list(outcome.samples.columns[2:3]) == ["m"]


def test_bad_engine_options(tmp_path):
    with pytest.raises(ConfigError, match="workers must be an integer >= 1"):
        run_sweep(make_study(), tmp_path, workers=0)
    with pytest.raises(ConfigError, match="chunk_size must be an integer >= 1"):
        run_sweep(make_study(), tmp_path, chunk_size=0)
    with pytest.raises(ConfigError, match="either workers or scheduler"):
        run_sweep(make_study(), tmp_path, workers=2, scheduler="tcp://127.0.0.1:1")


# -- command line ---------------------------------------------------------------------------------------------
def sweep_cli(capsys, *argv):
    try:
        code = main(["sweep", *argv])
    except SystemExit as exc:  # argparse's usage errors
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_writes_every_file(capsys, tmp_path):
    code, out, err = sweep_cli(capsys, "paper-circle-2d", "--set", "duration=2", "--samples", "5",
                               "--vary", "m=uniform:-10%:10%", "--seed", "1", "--out", str(tmp_path),
                               "--workers", "1")
    assert code == 0 and err == ""
    assert out.startswith("paper-circle-2d: 5 samples (5 ok, 0 diverged, 0 error); 5 run now, 0 resumed")
    for name in ("samples.parquet", "paths.parquet", "summary.json", "sweep.json"):
        assert (tmp_path / name).is_file()
    assert (tmp_path / "sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    code, out, err = sweep_cli(capsys, "paper-circle-2d", "--set", "duration=2", "--samples", "5",
                               "--vary", "m=uniform:-10%:10%", "--seed", "1", "--out", str(tmp_path),
                               "--quiet", "--no-figures")
    assert code == 0 and out == "" and err == ""


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.parametrize("argv, message", [
    (["--samples", "3", "--vary", "X_uuu=uniform:0:1"], "unknown name 'X_uuu' (did you mean 'X_uu'?)"),
    (["--samples", "3", "--vary", "m=uniform:1"], "vary.m: malformed distribution 'uniform:1'"),
    (["--samples", "3", "--vary", "m"], "--vary expects NAME=DIST"),
    (["--samples", "0"], "samples must be >= 1"),
    (["--samples", "-4"], "samples must be >= 1"),
    ([], "the number of samples is missing"),
    (["--samples", "3", "--seed", "-1"], "seed must be >= 0"),
    (["--samples", "3", "--workers", "0"], "workers must be an integer >= 1"),
    (["--samples", "3", "--chunk-size", "0"], "--chunk-size must be an integer >= 1"),
    (["--samples", "x"], "argument --samples: invalid int value: 'x'"),
    (["--samples", "3", "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"],
     "argument --scheduler: not allowed with argument --workers"),
    (["--samples", "3", "--scheduler", "nonsense"], "cannot reach the Dask scheduler at nonsense"),
])
def test_cli_bad_input_is_one_line_exit_2(capsys, tmp_path, argv, message):
    code, _, err = sweep_cli(capsys, "paper-circle-2d", "--out", str(tmp_path / "o"), *argv,
                             "--vary", "N_rr=normal:0%:10%")
    assert code == 2 and err.startswith("auvsim: error: ") and message in err
    assert err.count("\n") == 1


def test_cli_unreachable_scheduler_fails_fast(capsys, tmp_path):
    start = time.monotonic()
    code, _, err = sweep_cli(capsys, "paper-circle-2d", "--samples", "3", "--out", str(tmp_path),
                             "--vary", "m=uniform:-1%:1%", "--scheduler", f"tcp://127.0.0.1:{free_port()}")
    assert code == 2 and time.monotonic() - start < 10
    assert err.startswith("auvsim: error: cannot reach the Dask scheduler at tcp://127.0.0.1:")
    assert err.count("\n") == 1


def test_cli_reads_the_sweep_table(capsys, tmp_path):
    path = tmp_path / "study.toml"
    path.write_text(scenario_to_toml(SHORT) + '\n[sweep]\nsamples = 4\nseed = 5\nchunk_size = 3\n'
                    'vary = { m = "uniform:-10%:10%", "x0.psi" = "uniform:0:0.1" }\n')
    code, _, err = sweep_cli(capsys, str(path), "--out", str(tmp_path / "a"), "--workers", "1", "--quiet",
                             "--vary", "x0.psi=uniform:0.2:0.3", "--vary", "N_rr=normal:0%:10%")
    assert code == 0, err
    rows = pd.read_parquet(tmp_path / "a" / "samples.parquet")
    assert list(rows.columns[2:5]) == ["m", "x0.psi", "N_rr"] and len(rows) == 4
    assert rows["x0.psi"].between(0.2, 0.3).all()
    assert len(list((tmp_path / "a" / "parts").iterdir())) == 2  # chunk_size = 3 from the table
    study, _ = load_study(str(path))
    assert study.samples == 4 and study.seed == 5 and study.names == ("m", "x0.psi")
    path.write_text(scenario_to_toml(SHORT) + "\n[sweep]\nsampels = 4\n")
    code, _, err = sweep_cli(capsys, str(path), "--out", str(tmp_path / "b"))
    assert code == 2 and "unknown key 'sweep.sampels' (did you mean 'samples'?)" in err


def test_cli_interrupt_says_how_to_resume(capsys, tmp_path, monkeypatch):
    import auvsim.sweep

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(auvsim.sweep, "run_sweep", interrupted)
    code, _, err = sweep_cli(capsys, "paper-circle-2d", "--samples", "3", "--out", str(tmp_path),
                             "--vary", "m=uniform:-1%:1%")
    assert code == 130
    assert err == (f"auvsim: interrupted: 0 of 3 samples are saved in {tmp_path}; "
                   "run the same command again to resume\n")


def test_progress_shows_done_rate_and_eta_of_this_run():
    bar = SampleProgress(100, enabled=False, desc="circle")
    bar.update(20, 100)  # 20 samples were saved by an earlier run
    assert bar.format(0.6, 10.0) == "circle: 60/100 samples |##############          | 4 samples/s, ETA 0:10"
    assert bar.format(0.2, 0.0).endswith("? samples/s, ETA ?")
