"""Sweeps under faults (issue 14): what the cluster exposes, how much planning holds, lost workers."""

import ipaddress
import operator
import os
import signal
import socket
import subprocess
import sys
import tracemalloc

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("pandas")
pytest.importorskip("pyarrow")
distributed = pytest.importorskip("distributed")
psutil = pytest.importorskip("psutil")  # a dependency of distributed

from auvsim.sweep import MAX_SAMPLES, IncompleteSweep, Study, run_sweep  # noqa: E402
from auvsim.sweep.driver import MAX_CHUNK_SIZE, default_chunk_size, missing_chunks, plan_chunks  # noqa: E402
from auvsim.sweep.engine import IN_FLIGHT_PER_WORKER, open_engine  # noqa: E402
from auvsim.sweep.store import completed_samples  # noqa: E402

from test_sweep import assert_same_results  # noqa: E402
from test_sweep_input import ARGS, SHORT, VARY, auvsim_process, one_error_line, study, sweep_cli  # noqa: E402
from profiles import examples  # noqa: E402


# -- item 1: the local cluster listens on loopback only ----------------------------------------------
def listening(pids):
    """``(pid, ip, port)`` of every listening TCP socket (IPv4 and IPv6) of the processes ``pids``."""
    out = set()
    for pid in pids:
        try:
            connections = psutil.Process(pid).net_connections(kind="tcp")
        except (psutil.NoSuchProcess, psutil.ZombieProcess):
            continue
        out.update((pid, c.laddr.ip, c.laddr.port) for c in connections if c.status == psutil.CONN_LISTEN)
    return out


def process_tree():
    me = psutil.Process()
    return [me.pid, *(p.pid for p in me.children(recursive=True))]


def test_local_cluster_listens_on_loopback_only(tmp_path):
    """Every socket the sweep opens (scheduler, its HTTP endpoints, nannies, workers) is bound to 127.0.0.1."""
    before = listening(process_tree())
    seen = []

    def look(done, total):
        if done > 0 and not seen:  # mid-sweep, with the cluster up and working
            seen.append(listening(process_tree()) - before)

    run_sweep(study(samples=4), tmp_path, workers=2, chunk_size=1, figures=False, progress=look)
    sockets = seen[0]
    # scheduler + its HTTP server in this process, and per worker its nanny (here) and the worker itself
    assert len(sockets) >= 2 + 2 * 2, sockets
    assert len({pid for pid, _, _ in sockets}) >= 3  # this process and the two worker processes
    exposed = [s for s in sockets if not ipaddress.ip_address(s[1]).is_loopback]
    assert exposed == []
    assert {ip for _, ip, _ in sockets} == {"127.0.0.1"}




# -- item 5: bounded sizes and lazy planning ------------------------------------------------------------
@pytest.mark.parametrize("argv, message", [
    (["--chunk-size", str(MAX_CHUNK_SIZE + 1)], f"--chunk-size must be <= {MAX_CHUNK_SIZE} (a chunk's rows are "
                                                f"held in memory), got {MAX_CHUNK_SIZE + 1}"),
    (["--workers", "99999999999999999999"], "--workers must be <= "),
])
def test_engine_sizes_are_bounded(capsys, tmp_path, argv, message):
    code, _, err = sweep_cli(capsys, "paper-circle-2d", "--samples", "3", "--vary", VARY[0],
                             "--out", str(tmp_path / "o"), *argv)
    assert code == 2 and message in one_error_line(err)
    assert not (tmp_path / "o").exists()


def test_planning_the_largest_study_takes_little_memory():
    """A study of MAX_SAMPLES samples, a quarter of them committed in 2500 scattered runs: building it and
    cutting every missing sample into chunks peaks at well under a megabyte (a list of the missing
    indices alone would take 6 MB, a set of the committed ones 13 MB)."""
    runs = [(k * 400, k * 400 + 100) for k in range(MAX_SAMPLES // 400)]
    tracemalloc.start()
    try:
        big = Study(SHORT, VARY, MAX_SAMPLES, 1)
        size = default_chunk_size(big.samples, 2)
        count, first, last = 0, None, None
        for chunk in missing_chunks(runs, big.samples, size):
            first = chunk if first is None else first
            last = chunk
            count += len(chunk)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert size == 100 and count == MAX_SAMPLES - MAX_SAMPLES // 4
    assert first == list(range(100, 200)) and last == list(range(MAX_SAMPLES - 100, MAX_SAMPLES))
    assert peak < 500_000, peak


@settings(max_examples=examples(200), deadline=None)
@given(done=st.sets(st.integers(0, 59)), samples=st.integers(1, 60), size=st.integers(1, 9))
def test_lazy_chunks_are_the_chunks_of_the_missing_indices(done, samples, size):
    """missing_chunks on runs gives what plan_chunks gives on the explicit list of missing indices."""
    done = sorted(i for i in done if i < samples)
    runs = []
    for i in done:
        if runs and runs[-1][1] == i:
            runs[-1][1] = i + 1
        else:
            runs.append([i, i + 1])
    expected = plan_chunks([i for i in range(samples) if i not in set(done)], size)
    assert list(missing_chunks([tuple(r) for r in runs], samples, size)) == expected


def test_the_cluster_is_fed_a_few_tasks_at_a_time():
    """Of a million chunks, the Dask engine takes from the iterator only those it has submitted:
    IN_FLIGHT_PER_WORKER per worker ahead of the ones it handed back."""
    pulled = []

    def chunks():
        for k in range(10**6):
            pulled.append(k)
            yield [k]

    with open_engine(workers=2) as engine:
        results = engine.map(operator.is_, {}, chunks())  # a builtin: picklable, returns False
        got = [next(results) for _ in range(5)]
        assert len(pulled) <= IN_FLIGHT_PER_WORKER * 2 + 5
        results.close()
    assert [rows for _, rows in got] == [False] * 5 and len({tuple(c) for c, _ in got}) == 5




# -- item 7: a cluster that loses its only worker ---------------------------------------------------------
def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def dask_cli(*argv):
    return subprocess.Popen([sys.executable, "-m", "dask", *argv], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)


def stop(*procs):
    for proc in procs:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)


def test_a_cluster_whose_only_worker_dies_fails_and_keeps_the_chunks(tmp_path):
    """`dask scheduler` + one `dask worker --no-nanny`, SIGKILLed after the first commit: the sweep stops
    with IncompleteSweep once the cluster has had no worker for worker_timeout, the committed chunks
    stay, and rerunning (here in-process) finishes with the rows of an uninterrupted run."""
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    scheduler = dask_cli("scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard")
    worker = dask_cli("worker", address, "--host", "127.0.0.1", "--no-nanny", "--nthreads", "1",
                      "--no-dashboard")
    slow = Study(SHORT.with_settings({"duration": 4.0, "path": "reference"}), VARY, 12, 5)
    killed = []

    def kill_once(done, total):
        if done > 0 and not killed:
            os.killpg(worker.pid, signal.SIGKILL)
            killed.append(done)

    try:
        with distributed.Client(address, timeout="30s", set_as_default=False) as client:
            client.wait_for_workers(1, timeout=60)
        with pytest.raises(IncompleteSweep) as info:
            run_sweep(slow, tmp_path / "cluster", scheduler=address, chunk_size=1, figures=False,
                      progress=kill_once, worker_timeout=2)
    finally:
        stop(worker, scheduler)
    saved = completed_samples(tmp_path / "cluster")
    assert killed and 0 < len(saved) < 12
    assert str(info.value) == (f"the Dask scheduler at {address} has had no workers for 2 s; {len(saved)} of 12 "
                               f"samples are saved in {tmp_path / 'cluster'}; rerun the same command to compute "
                               "the rest")
    assert not (tmp_path / "cluster" / "samples.parquet").exists()
    outcome = run_sweep(slow, tmp_path / "cluster", workers=1, figures=False)
    assert (outcome.computed, outcome.reused) == (12 - len(saved), len(saved))
    run_sweep(slow, tmp_path / "whole", workers=1, chunk_size=12, figures=False)
    assert_same_results(tmp_path / "whole", tmp_path / "cluster")


def test_an_incomplete_sweep_is_one_line_and_exit_1(capsys, tmp_path, monkeypatch):
    import auvsim.sweep

    def no_workers(*args, **kwargs):
        raise IncompleteSweep("the Dask scheduler at tcp://h:1 has had no workers for 30 s; 2 of 6 samples ...")

    monkeypatch.setattr(auvsim.sweep, "run_sweep", no_workers)
    code, out, err = sweep_cli(capsys, *ARGS, "--out", str(tmp_path))
    assert code == 1 and out == ""
    assert err == "auvsim: error: the Dask scheduler at tcp://h:1 has had no workers for 30 s; 2 of 6 samples ...\n"




# -- item 13: a bad scheduler address ------------------------------------------------------------------
@pytest.mark.parametrize("address, reason", [
    ("nonsense", "missing port number in address 'nonsense'"),
    ("foo://x:1", "unknown address scheme 'foo'"),
    ("tls://127.0.0.1:1", "tls:// needs Dask's TLS settings"),
])
def test_a_bad_scheduler_address_is_exactly_one_line(tmp_path, address, reason):
    proc = auvsim_process("sweep", "paper-circle-2d", "--samples", "2", "--vary", VARY[0],
                          "--out", str(tmp_path / "o"), "--scheduler", address)
    assert proc.returncode == 2 and proc.stdout == ""
    line = one_error_line(proc.stderr)
    assert line.startswith(f"auvsim: error: cannot reach the Dask scheduler at {address}: ") and reason in line
    assert not (tmp_path / "o").exists()


