"""Chunked sweeps: the same rows in this process and on a real Dask cluster (127.0.0.1, 2 worker
processes), a worker killed mid-sweep, Ctrl-C and --resume, refused resumes, blow-ups as rows."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from functools import partial
from pathlib import Path

import pyarrow.dataset as ds
import pytest

from dzsym.cli import main
from dzsym.load import load_case
from dzsym.sweep.runner import local_cluster, run_chunked_sweep
from dzsym.sweep.store import read_store
from dzsym.testing import properties

pytestmark = pytest.mark.simulation

FIRST_ORDER = str(Path(__file__).resolve().parents[2] / "docs" / "examples" / "first_order.py")
SAMPLES, T_FINAL = 300, 0.05
#: Columns that say where and how fast a draw ran, not what it is.
RUNTIME = ["wall_seconds", "worker", "chunk"]


@pytest.fixture(scope="module")
def case():
    return load_case(FIRST_ORDER)


@pytest.fixture(scope="module")
def reference(case, tmp_path_factory):
    """The sweep in this process (the embedded default), chunks of 64."""
    store = tmp_path_factory.mktemp("reference") / "store"
    outcome = run_chunked_sweep(case, samples=SAMPLES, seed=7, t_final=T_FINAL, chunk=64, store=store)
    assert outcome.done == SAMPLES and outcome.workers["this process"]["compiled"]
    return read_store(store)[1]


@pytest.fixture(scope="module")
def cluster():
    with local_cluster(2) as running:
        yield running


def _draws(store) -> list:
    return sorted(ds.dataset(str(store), format="parquet").to_table(columns=["draw"]).column("draw").to_pylist())


def test_two_dask_workers_give_the_rows_of_the_local_run(case, reference, cluster, tmp_path, capsys):
    store = tmp_path / "store"
    code = main(["sweep", FIRST_ORDER, "--samples", str(SAMPLES), "--seed", "7", "--t-final", str(T_FINAL),
                 "--chunk", "25", "--scheduler", cluster.scheduler_address, "--store", str(store), "--json"])
    captured = capsys.readouterr()
    summary = json.loads(captured.out)  # stdout is the JSON alone
    assert code == 0 and summary["done"] == SAMPLES and summary["ran"] == SAMPLES
    assert len(summary["workers"]) == 2 and sorted(summary["compiled_workers"]) == sorted(summary["workers"])
    assert _draws(store) == list(range(SAMPLES))
    rows = read_store(store)[1]
    assert rows.drop(RUNTIME).equals(reference.drop(RUNTIME))
    assert set(rows.column("worker").to_pylist()) == set(summary["workers"])


def test_a_worker_killed_mid_sweep_loses_and_duplicates_nothing(case, reference, tmp_path):
    store = tmp_path / "store"
    killed = {}
    with local_cluster(2) as running, running.get_client() as client:
        pids = client.run(os.getpid)

        def kill_a_busy_worker(state):
            if killed or state.done < 25:
                return
            busy = [address for address, keys in client.processing().items() if keys]
            if busy:
                killed[busy[0]] = pids[busy[0]]
                os.kill(pids[busy[0]], signal.SIGKILL)

        outcome = run_chunked_sweep(case, samples=SAMPLES, seed=7, t_final=T_FINAL, chunk=25, client=client,
                                    store=store, progress=kill_a_busy_worker)
    assert killed, "no worker was busy after the first chunk: the kill never happened"
    assert not outcome.interrupted and outcome.ran == SAMPLES
    assert _draws(store) == list(range(SAMPLES))  # every draw exactly once
    rows = read_store(store)[1]
    assert rows.drop(RUNTIME).equals(reference.drop(RUNTIME))


def test_ctrl_c_keeps_the_finished_chunks_and_resume_completes_them(case, reference, tmp_path, capsys):
    store = tmp_path / "store"
    command = [sys.executable, "-m", "dzsym.cli", "sweep", FIRST_ORDER, "--samples", str(SAMPLES * 4),
               "--seed", "7", "--t-final", str(T_FINAL), "--chunk", "20", "--store", str(store)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300  # a bound on the wait only: a loaded machine compiles and runs slower
    while len(list(store.glob("chunk-*.parquet"))) < 2 and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.02)
    process.send_signal(signal.SIGINT)
    _out, err = process.communicate(timeout=60)
    assert process.returncode == 130, err[-2000:]
    assert "--resume" in err and "interrupted after" in err
    kept = _draws(store)
    assert 0 < len(kept) < SAMPLES * 4 and len(kept) == len(set(kept))

    before = {p.name: p.read_bytes() for p in store.iterdir() if p.is_file()}
    assert main(["sweep", FIRST_ORDER, "--samples", str(SAMPLES * 4), "--seed", "8", "--t-final", str(T_FINAL),
                 "--store", str(store), "--resume"]) == 64
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "seed 7 (this run: 8)" in err
    assert {p.name: p.read_bytes() for p in store.iterdir() if p.is_file()} == before  # refused, untouched

    assert main(["sweep", FIRST_ORDER, "--samples", str(SAMPLES * 4), "--seed", "7", "--t-final", str(T_FINAL),
                 "--store", str(store), "--resume", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["skipped"] == len(kept) and summary["ran"] == SAMPLES * 4 - len(kept)
    assert _draws(store) == list(range(SAMPLES * 4))
    rows = read_store(store)[1]
    assert rows.slice(0, SAMPLES).drop(RUNTIME).equals(reference.drop(RUNTIME))


def test_a_store_of_another_law_is_refused_and_one_in_use_is_not_overwritten(case, tmp_path, capsys):
    store = tmp_path / "store"
    assert main(["sweep", FIRST_ORDER, "--samples", "4", "--t-final", "0.01", "--store", str(store)]) == 0
    capsys.readouterr()
    assert main(["sweep", "wang2004", "--samples", "4", "--t-final", "0.01", "--store", str(store), "--resume"]) == 64
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "law 'first_order'" in err and "source_hash" in err
    assert main(["sweep", FIRST_ORDER, "--samples", "4", "--t-final", "0.01", "--store", str(store)]) == 64
    assert "pass --resume" in capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["--workers", "0"], "--workers 0 must be >= 1"),
    (["--chunk", "0"], "--chunk 0 must be >= 1"),
    (["--resume"], "--resume needs --store"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"], "exclude each other"),
])
def test_bad_sweep_options_are_one_line_and_exit_64(argv, message, capsys):
    assert main(["sweep", FIRST_ORDER, "--samples", "2", *argv]) == 64
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err


def test_a_scheduler_that_does_not_answer_is_one_line(capsys):
    started = time.perf_counter()
    code = main(["sweep", FIRST_ORDER, "--samples", "2", "--scheduler", "tcp://127.0.0.1:9"])
    err = capsys.readouterr().err.strip()
    assert code == 64 and len(err.splitlines()) == 1 and "no Dask scheduler answered" in err
    assert time.perf_counter() - started < 40


def test_a_draw_that_blows_up_is_a_row_not_a_crash(case, tmp_path, monkeypatch, capsys):
    # The real integrator with a limit every run exceeds: each draw blows up, as a real one does.
    monkeypatch.setattr(properties, "simulate", partial(properties.simulate, default_limit=1e-3))
    store = tmp_path / "store"
    assert main(["sweep", FIRST_ORDER, "--samples", "5", "--t-final", "0.01", "--store", str(store), "--json"]) == 1
    summary = json.loads(capsys.readouterr().out)
    assert summary["blow_ups"] == 5 and summary["done"] == 5
    rows = read_store(store)[1].to_pylist()
    assert [r["verdict"] for r in rows] == ["blow-up"] * 5
    assert all(r["blowup_signal"] and r["blowup_time"] >= 0 and "exceeds its bound" in r["error"] for r in rows)
    assert all(r["margin_bounded"] is None for r in rows)


def test_without_a_compiler_a_worker_says_so_and_runs_in_memory(case, tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.delenv("CC", raising=False)
    outcome = run_chunked_sweep(case, samples=3, seed=7, t_final=0.01)
    entry = outcome.workers["this process"]
    assert entry["compiled"] is False and "no C compiler" in entry["note"]
    assert outcome.done == 3


def test_ctrl_c_of_a_terminal_on_local_workers_stops_the_sweep_cleanly(tmp_path):
    """SIGINT to the whole process group (a terminal's Ctrl-C): the workers ignore it, the sweep keeps its chunks."""
    store = tmp_path / "store"
    command = [sys.executable, "-m", "dzsym.cli", "sweep", FIRST_ORDER, "--samples", "3000", "--seed", "7",
               "--t-final", str(T_FINAL), "--chunk", "10", "--workers", "2", "--store", str(store)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    deadline = time.monotonic() + 60
    while not list(store.glob("chunk-*.parquet")) and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.05)
    os.killpg(process.pid, signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130, err[-2000:]
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err[-2000:]
    assert "--workers 2" in err and "--resume" in err
    kept = _draws(store)
    assert 0 < len(kept) < 3000 and len(kept) == len(set(kept))


def test_a_worker_accepts_a_case_sympy_rebuilds_differently_and_refuses_another():
    """Theorem 1's outputs hold ``Abs(1/m_r)``, which sympy rebuilds from a pickle as ``1/Abs(m_r)``: the
    unpickled case's source hash differs from the live case's, so a worker checks the hash of the payload
    it was sent (``payload_spec``), and still refuses a payload that is not the one the spec was made for."""
    from dzsym.codegen.emit import source_hash
    from dzsym.errors import CodegenError
    from dzsym.sweep.distributed import SweepSpec, case_payload, payload_spec, run_chunk

    theorem_1 = load_case("jasim_t1")
    key, payload = case_payload(theorem_1)
    spec = SweepSpec(seed=0, t_final=0.01, dt=theorem_1.horizons.dt, preset=None, parameters=(), initial_state=(),
                     properties=tuple(theorem_1.properties), source_hash=source_hash(theorem_1.loop))
    checked = payload_spec(spec, payload)
    assert checked.payload_hash != spec.source_hash  # the reason this spec carries two hashes
    assert run_chunk(payload, key, checked, 0, []).table.num_rows == 0
    other_key, other = case_payload(load_case("jasim_t2"))
    with pytest.raises(CodegenError, match="source hash"):
        run_chunk(other, other_key, checked, 0, [])
