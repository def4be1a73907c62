"""Sweeps on a Dask cluster started by the test: `dask scheduler` and `dask worker` on 127.0.0.1."""

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from auvsim import load_scenario
from auvsim.cli import main
from auvsim.sweep import Study, run_sweep

distributed = pytest.importorskip("distributed")

from test_sweep import assert_same_results  # noqa: E402 - after the skip

SHORT = load_scenario("paper-circle-2d").with_settings({"duration": 1.0})
VARY = ("m=uniform:-10%:10%", "N_rr=normal:0%:10%", "x0.u=uniform:0:1000")  # some samples diverge


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def dask_cli(*argv):
    """`dask ...` with this interpreter, output discarded."""
    return subprocess.Popen([sys.executable, "-m", "dask", *argv], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)


@pytest.fixture(scope="module")
def cluster():
    """A scheduler and two single-threaded worker processes (each under a nanny) on loopback."""
    address = f"tcp://127.0.0.1:{free_port()}"
    port = address.rsplit(":", 1)[1]
    scheduler = dask_cli("scheduler", "--host", "127.0.0.1", "--port", port, "--no-dashboard")
    workers = dask_cli("worker", address, "--host", "127.0.0.1", "--nworkers", "2", "--nthreads", "1",
                       "--no-dashboard", "--death-timeout", "60")
    try:
        with distributed.Client(address, timeout="30s", set_as_default=False) as client:
            client.wait_for_workers(2, timeout=60)
        yield address
    finally:
        for proc in (workers, scheduler):
            os.killpg(proc.pid, signal.SIGTERM)
        for proc in (workers, scheduler):
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:  # pragma: no cover - a stuck process
                os.killpg(proc.pid, signal.SIGKILL)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("in-process")
    run_sweep(Study(SHORT, VARY, 16, 5), out, workers=1, chunk_size=16, figures=False)
    return out


def test_existing_cluster_gives_the_same_rows(cluster, reference, tmp_path, capsys):
    code = main(["sweep", "paper-circle-2d", "--set", "duration=1", "--samples", "16", "--seed", "5",
                 *[a for v in VARY for a in ("--vary", v)], "--out", str(tmp_path), "--scheduler", cluster,
                 "--chunk-size", "3", "--no-figures", "--quiet"])
    assert code == 0, capsys.readouterr().err
    assert_same_results(reference, tmp_path)


def test_lost_worker_is_retried(cluster, tmp_path):
    """Kill one worker process mid-sweep: Dask reruns its task elsewhere and no row is lost or doubled."""
    slow = Study(SHORT.with_settings({"duration": 4.0, "path": "reference"}), VARY[:2], 10, 5)  # ~0.1 s each
    run_sweep(slow, tmp_path / "in-process", workers=1, figures=False)
    with distributed.Client(cluster, set_as_default=False) as client:
        before = client.run(os.getpid)
    victim = sorted(before.values())[0]
    killed = []

    def kill_once(done, total):
        if done > 0 and not killed:
            os.kill(victim, signal.SIGKILL)
            killed.append(done)

    outcome = run_sweep(slow, tmp_path / "cluster", scheduler=cluster, chunk_size=1, figures=False,
                        progress=kill_once)
    assert killed and killed[0] < 10 and outcome.computed == 10
    assert_same_results(tmp_path / "in-process", tmp_path / "cluster")
    assert len(list(Path(tmp_path, "cluster", "parts").glob("part-*.parquet"))) == 10



def _as_from_a_terminal() -> None:
    """SIGINT handled by default in the child, as a command started from a terminal has it.

    A suite started as a background job (``.ci/run &``) runs with SIGINT ignored, which every child
    inherits and Python keeps; Ctrl-C then does nothing, by design.  That, not the sweep, was why
    this test failed in such runs on 2026-12-23.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.parametrize("sig, group", [(signal.SIGINT, True), (signal.SIGTERM, False)],
                         ids=["ctrl-c-to-the-group", "sigterm-to-the-command"])
def test_ctrl_c_on_a_local_cluster_keeps_the_chunks_and_exits_130(sig, group, tmp_path):
    """SIGINT to the whole process group, as a terminal sends it, or SIGTERM to the command alone, as a
    service manager or `kill PID` sends it: one line, exit 130, parts kept, no worker process left."""
    psutil = pytest.importorskip("psutil")  # a dependency of distributed
    out = tmp_path / "interrupted"
    # 20 000 samples: far more than can finish between the first part and the signal.  If the command
    # does not exit, SIGABRT makes Python's fault handler print every thread's stack into the failure.
    proc = subprocess.Popen(
        [sys.executable, "-m", "auvsim", "sweep", "paper-circle-2d", "--set", "duration=20", "--samples", "20000",
         "--vary", "m=uniform:-10%:10%", "--out", str(out), "--workers", "2", "--chunk-size", "5"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
        env=dict(os.environ, PYTHONFAULTHANDLER="1"), preexec_fn=_as_from_a_terminal)
    deadline = time.monotonic() + 120
    while not list(out.glob("parts/part-*.parquet")) and time.monotonic() < deadline:
        time.sleep(0.02)
    children = psutil.Process(proc.pid).children(recursive=True)
    assert children  # the local cluster's worker processes
    if group:
        os.killpg(proc.pid, sig)
    else:
        proc.send_signal(sig)
    try:
        stdout, stderr = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGABRT)
        stdout, stderr = proc.communicate(timeout=30)
        pytest.fail(f"the command did not exit within 60 s of the signal; its threads:\n{stderr[-6000:]}")
    _, alive = psutil.wait_procs(children, timeout=30)
    assert alive == []
    assert proc.returncode == 130 and stdout == "", (stdout[-500:], stderr[-500:])
    saved = len(list(out.glob("parts/part-*.parquet"))) * 5
    assert stderr == (f"auvsim: interrupted: {saved} of 20000 samples are saved in {out}; "
                      "run the same command again to resume\n")
    assert 0 < saved < 20000 and not (out / "samples.parquet").exists()


def test_a_worker_that_outlives_its_cluster_is_killed_within_the_bound():
    """A process still running SHUTDOWN_TIMEOUT after the cluster closed (one that ignores SIGTERM, as a
    worker busy compiling may seem to) is killed, so that the command's exit never waits for it."""
    psutil = pytest.importorskip("psutil")
    from auvsim.sweep import engine

    stubborn = subprocess.Popen([sys.executable, "-c", "import signal, time; "
                                 "signal.signal(signal.SIGTERM, signal.SIG_IGN); time.sleep(120)"])
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()

    class Nanny:  # what _worker_processes reads of a LocalCluster's nannies
        def __init__(self, pid):
            self.process = type("WorkerProcess", (), {"pid": pid})()

    cluster = type("Cluster", (), {"workers": {"a": Nanny(stubborn.pid), "b": Nanny(gone.pid), "c": Nanny(None)}})()
    try:
        processes = engine._worker_processes(cluster)
        assert [p.pid for p in processes] == [stubborn.pid]  # the exited one, and one without a process, skipped
        assert engine._worker_processes(None) == []  # a remote scheduler: nothing of ours to reap
        start = time.monotonic()
        killed = engine._reap(processes, timeout=0.5)
        assert [p.pid for p in killed] == [stubborn.pid] and not psutil.pid_exists(stubborn.pid)
        assert time.monotonic() - start < 5
    finally:
        stubborn.kill()
