"""Claims decided region by region in a process pool give the serial verdicts; a dying worker is an error."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import sympy as sp

from dzsym.derive.derivation import Claim, Derivation
from dzsym.load import bundled_cases
from dzsym.prove.check import ClaimDecision, ProverSettings, _clear_positive_denominator
from dzsym.prove.suite import claims_of, verify

pytestmark = pytest.mark.solver

x, y = sp.symbols("x y", real=True)


def _toy(name, rate, bound):
    return Derivation(name=name, title=name, source="test", dynamics={x: rate}, lyapunov=x**2 / 2, signals=(y,),
                      claims=(Claim(name, bound),))


#: Expected proved, refuted by z3 on region 4 of 7 and on later ones: the verdict must name region 4, as in series.
MANY_REFUTED = _toy("many_refuted", -x + (y**2 + 1) * sp.sign(x - 1) * sp.sign(x + 2) - sp.sign(x),
                    -x**2 + 3 * sp.Abs(x))
#: Proved on every region of its split.
PROVED = _toy("proved_regions", -x - sp.sign(x - 1) - sp.sign(x + 1) * sp.sign(x - 1), -x**2 + 2 * sp.Abs(x))
#: Undefined where x <= 0: an error verdict (raised during the split).
UNDEFINED = _toy("undefined", -x + sp.Piecewise((-x, x > 0)), -x**2)


def _pairs(*derivations):
    return [(d, c) for d in derivations for c in d.claims]


def _shape(verdict):
    """Everything a verdict says except how long it took."""
    regions = [(r.conditions, r.verdict, r.method, r.blocks) for r in verdict.regions]
    return (verdict.claim_id, verdict.verdict, verdict.status, verdict.method, regions, verdict.counterexample,
            verdict.residual_value, verdict.note)


def _slow_first_regions(monkeypatch):
    """Make later regions finish first in the workers (the patch is inherited by the fork)."""
    decide = ClaimDecision.decide_region

    def reversed_finish(self, index, proved_blocks):
        time.sleep(0.02 * max(0, 8 - index))
        return decide(self, index, proved_blocks)

    monkeypatch.setattr(ClaimDecision, "decide_region", reversed_finish)


def test_toy_claims_have_several_regions_each():
    pairs = _pairs(MANY_REFUTED, PROVED)
    verdicts = verify(pairs, settings=ProverSettings(cross_check=False))
    refuted, proved = verdicts
    assert refuted.verdict == "refuted" and refuted.counterexample
    assert "region 4/7" in refuted.method and len(refuted.regions) == 4
    assert proved.verdict == "proved" and len(proved.regions) >= 3


def test_refuted_proved_and_failing_claims_give_the_serial_verdicts_whatever_order_workers_finish(monkeypatch):
    pairs = _pairs(MANY_REFUTED, UNDEFINED, PROVED)
    serial = verify(pairs)
    _slow_first_regions(monkeypatch)
    parallel = verify(pairs, jobs=2)
    assert [_shape(v) for v in parallel] == [_shape(v) for v in serial]
    assert [v.verdict for v in serial] == ["refuted", "error", "proved"]


@pytest.fixture(scope="module")
def bundled_both_ways():
    pairs = claims_of(bundled_cases())
    return verify(pairs), verify(pairs, jobs=2)


def test_bundled_claims_give_the_same_verdicts_regions_and_counterexamples_in_two_processes(bundled_both_ways):
    serial, parallel = bundled_both_ways
    assert [_shape(v) for v in parallel] == [_shape(v) for v in serial]
    assert all(v.passed for v in parallel), [v.note for v in parallel]
    assert sum(v.counterexample is not None for v in parallel) == 3


def test_a_worker_that_dies_makes_its_claim_an_error_and_the_others_go_on(monkeypatch):
    decide = ClaimDecision.decide_region

    def dies_on_one_claim(self, index, proved_blocks):
        if self.claim.id == "proved_regions" and index == 1:
            os._exit(3)  # a worker killed mid-region (a segfault in a solver, the OOM killer)
        return decide(self, index, proved_blocks)

    pairs = _pairs(MANY_REFUTED, PROVED)
    serial = verify(pairs)
    monkeypatch.setattr(ClaimDecision, "decide_region", dies_on_one_claim)
    refuted, crashed = verify(pairs, jobs=2)
    assert crashed.verdict == "error" and crashed.status == "FAIL"
    assert "a prover process died" in crashed.note and "\n" not in crashed.note
    assert _shape(refuted) == _shape(serial[0])


def _children(pid: int) -> set:
    path = Path(f"/proc/{pid}/task/{pid}/children")
    return {int(p) for p in path.read_text().split()} if path.exists() else set()


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="reads a process's children from /proc")
def test_ctrl_c_exits_130_and_leaves_no_worker_behind():
    process = subprocess.Popen([sys.executable, "-m", "dzsym.cli", "verify", "jasim_t2", "--jobs", "2"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while len(_children(process.pid)) < 2 and time.monotonic() < deadline and process.poll() is None:
            time.sleep(0.05)
        workers = _children(process.pid)
        assert len(workers) >= 2, "the pool never started"
        time.sleep(0.3)
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130, stderr
    assert "interrupted" in stderr and "Traceback" not in stderr
    time.sleep(0.2)
    assert not [pid for pid in workers if Path(f"/proc/{pid}").exists()
                and "Z" not in Path(f"/proc/{pid}/stat").read_text().split()[2]]


@pytest.mark.parametrize("expr", [
    x / 2 + y / 3, 2 * x / 3 + 4 * y / 3, x + y, sp.Abs(x / 2) * y + x / 2, x**2 / 6 - x * y / 4 + sp.Rational(1, 3),
    x / (2 * (y**2 + 1)) + 1, 3 * x * y,
])
def test_clearing_number_denominators_gives_what_together_gives(expr):
    numerator, denominator = sp.fraction(sp.together(expr))
    expected = sp.expand(numerator) if denominator != 1 and denominator.is_positive else expr
    assert _clear_positive_denominator(expr) == expected
