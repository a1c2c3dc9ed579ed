"""Ctrl-C, for real: SIGINT sent to dzsym in a subprocess, every run bounded in time.

A law file looping at import stops with exit 130 every time; a Ctrl-C that lands in a library's
garbage-collector callback (which Python would print as "Exception ignored" and drop) still stops the
run; Ctrl-C during ``dzsym mutate``, sent to the whole process group as a terminal does, ends the
workers without a traceback; a huge sweep into a store starts its first chunks at the memory of a small one.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "docs" / "examples"
FIRST_ORDER = str(EXAMPLES / "first_order.py")

#: A law file that says it has started (on stderr: a law's prints go there) and then never finishes
#: importing. With ``gc_trap`` it registers a garbage-collector callback that is busy most of the time
#: and allocates all the while, so that a SIGINT nearly always arrives inside the callback.
LOOPING = """import sys
{gc_trap}print("looping", flush=True)
while True:
    junk = [[] for _ in range(1000)]
"""
GC_TRAP = """import gc, time
def gc_callback(phase, info):
    if phase == "start":
        until = time.perf_counter() + 0.02
        while time.perf_counter() < until:
            pass
gc.callbacks.append(gc_callback)
"""


def _start(argv, **options):
    return subprocess.Popen([sys.executable, "-m", "dzsym.cli", *argv], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **options)


def _wait_for_line(process, text: str, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = process.stderr.readline()
        if text in line:
            return
        if not line and process.poll() is not None:
            break
    process.kill()
    pytest.fail(f"{text!r} never appeared on stderr")


def _interrupt(process, *, timeout: float, group: bool = False):
    if group:
        os.killpg(process.pid, signal.SIGINT)
    else:
        process.send_signal(signal.SIGINT)
    try:
        _, err = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        process.communicate()
        pytest.fail(f"still running {timeout} s after Ctrl-C")
    return process.returncode, err


@pytest.mark.parametrize("trap", [False, True], ids=["plain loop", "Ctrl-C inside a gc callback"])
@pytest.mark.parametrize("attempt", range(3))
def test_ctrl_c_stops_a_law_file_that_loops_at_import(trap, attempt, tmp_path):
    law = tmp_path / "law.py"
    law.write_text(LOOPING.format(gc_trap=GC_TRAP if trap else ""))
    process = _start(["verify", str(law)])
    _wait_for_line(process, "looping", timeout=120)
    time.sleep(0.2 * attempt)  # a different moment of the loop each attempt
    code, err = _interrupt(process, timeout=15)
    assert code == 130, err
    assert "interrupted" in err and "Traceback" not in err


def test_the_handler_defers_an_interrupt_out_of_a_gc_callback_in_this_process():
    code = ("import gc, signal, time\nfrom dzsym import interrupts\nassert interrupts.install()\n" + GC_TRAP +
            "try:\n    while True:\n        junk = [[] for _ in range(1000)]\n"
            "        if time.perf_counter() > DEADLINE: break\n"
            "except KeyboardInterrupt:\n    print('stopped')\n")
    process = subprocess.Popen([sys.executable, "-c", "import time\nDEADLINE = time.perf_counter() + 30\n" + code],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(3)  # imported and looping
    for _ in range(5):  # repeated Ctrl-Cs: the first ends the loop, the others find it gone
        if process.poll() is not None:
            break
        process.send_signal(signal.SIGINT)
        time.sleep(0.5)
    out, err = process.communicate(timeout=30)
    assert "stopped" in out and "Exception ignored" not in err, err


def test_ctrl_c_during_mutate_ends_its_workers_without_a_traceback():
    process = _start(["mutate", FIRST_ORDER, "--jobs", "2"], start_new_session=True)
    time.sleep(10)  # loaded, the pool's workers busy with their first mutants
    assert process.poll() is None
    code, err = _interrupt(process, timeout=30, group=True)
    assert code == 130, err
    assert "Traceback" not in err and "interrupted" in err, err


def _peak_mib(pid: int) -> float:
    with open(f"/proc/{pid}/status", encoding="ascii") as status:
        for line in status:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads the peak memory from /proc")
def test_a_huge_sweep_into_a_store_starts_at_the_memory_of_a_small_one(tmp_path):
    peaks = {}
    # The small sweep is 1,000 draws, not 10: since start-up got faster, 10 draws could end before the
    # Ctrl-C, and a signal that lands while the interpreter shuts down ends the process by SIGINT.
    for samples in (1000, 10**9):
        store = tmp_path / f"{samples}.sweep"
        process = _start(["sweep", FIRST_ORDER, "--samples", str(samples), "--chunk", "1", "--t-final", "0.2",
                          "--store", str(store)])
        deadline = time.monotonic() + 180
        while len(list(store.glob("chunk-*.parquet"))) < 3 and time.monotonic() < deadline:
            time.sleep(0.05)
        peaks[samples] = _peak_mib(process.pid)
        code, err = _interrupt(process, timeout=60)
        assert code == 130 and "--resume" in err, err
    # 64 MiB: far above a list of 1,000 draws' tasks, far below the gigabytes a list of 10**9 draws' tasks takes
    assert peaks[10**9] < peaks[1000] + 64, peaks


@pytest.mark.parametrize("attempt", range(3))
def test_ctrl_c_while_claims_are_decided_stops_verify_every_time(attempt):
    # The falsifier runs hypothesis, whose garbage-collector callback is where a Ctrl-C used to be dropped.
    # Theorem 1's three claims take seconds to decide (law W's one claim about 1.4 s, which the latest
    # interrupt, 1.9 s after the header, could miss: the run had ended with exit 0).
    process = _start(["verify", "jasim_t1", "--jobs", "1"])
    deadline = time.monotonic() + 120
    while "claim" not in process.stdout.readline() and time.monotonic() < deadline:
        pass  # until the table's header: the claims are being decided
    time.sleep(0.5 + 0.7 * attempt)
    code, err = _interrupt(process, timeout=20)
    assert code == 130, err
    assert "Traceback" not in err and "Exception ignored" not in err, err
