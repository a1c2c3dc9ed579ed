"""A Ctrl-C while a claim is decided stops the run: it is never reported as the claim's error verdict.

z3's bindings are ctypes. A KeyboardInterrupt raised while ctypes converts a call's arguments comes
out as ``ctypes.ArgumentError: argument 1: KeyboardInterrupt:``, which the provers' "no crash loses a
claim" handler used to turn into an ``error`` verdict (exit 1 instead of 130; once in about 30 Ctrl-Cs
half a second into ``dzsym verify jasim_t1``, and z3 later aborted on a reference count).
"""

from __future__ import annotations

import ctypes
import os
import signal
from pathlib import Path

import pytest
import sympy as sp

from dzsym import interrupts
from dzsym.cli import main
from dzsym.cli import verify as cli_verify
from dzsym.derive.derivation import Claim, Derivation
from dzsym.prove import check
from dzsym.prove.check import ProverSettings, prove_claim
from dzsym.prove.deadline import within_deadline

FIRST_ORDER = Path(__file__).resolve().parents[2] / "docs" / "examples" / "first_order.py"
x = sp.Symbol("x", real=True)
TOY = Derivation(name="toy", title="toy", source="test", dynamics={x: -x}, lyapunov=x**2 / 2,
                 claims=(Claim("C", -x**2),))


class _InterruptedConversion:
    @classmethod
    def from_param(cls, value):
        raise KeyboardInterrupt


def _argument_error_from_a_ctrl_c() -> ctypes.ArgumentError:
    """The exception ctypes itself makes of a KeyboardInterrupt raised while converting an argument."""
    absolute = ctypes.CDLL(None).abs
    absolute.argtypes = [_InterruptedConversion]
    try:
        absolute(1)
    except ctypes.ArgumentError as error:
        return error
    raise AssertionError("ctypes did not call from_param")


def test_ctypes_turns_a_ctrl_c_in_argument_conversion_into_argument_error():
    assert "KeyboardInterrupt" in str(_argument_error_from_a_ctrl_c())


@pytest.mark.parametrize("error", [
    pytest.param(_argument_error_from_a_ctrl_c(), id="ctypes-argument-error"),
    pytest.param(ValueError("raised in a finally"), id="chained"),
])
def test_a_ctrl_c_in_disguise_is_raised_again(error):
    if isinstance(error, ValueError):
        error.__context__ = KeyboardInterrupt()
    with pytest.raises(KeyboardInterrupt):
        interrupts.raise_if_interrupted(error, since=interrupts.received())


def test_an_ordinary_error_is_not_an_interrupt():
    absolute = ctypes.CDLL(None).abs
    absolute.argtypes = [ctypes.c_int]
    with pytest.raises(ctypes.ArgumentError) as caught:
        absolute("one")
    interrupts.raise_if_interrupted(caught.value, since=interrupts.received())
    interrupts.raise_if_interrupted(ValueError("no model"), since=interrupts.received())


def test_any_error_after_a_ctrl_c_the_handler_took_is_an_interrupt(monkeypatch):
    since = interrupts.received()
    monkeypatch.setitem(interrupts._state, "received", since + 1)
    with pytest.raises(KeyboardInterrupt):
        interrupts.raise_if_interrupted(ValueError("whatever it became"), since=since)


@pytest.mark.solver
def test_prove_claim_stops_on_an_interrupted_solver_call_and_reports_other_errors(monkeypatch):
    def interrupted(self):
        raise _argument_error_from_a_ctrl_c()

    monkeypatch.setattr(check.ClaimDecision, "prepare", interrupted)
    with pytest.raises(KeyboardInterrupt):
        prove_claim(TOY, "C", ProverSettings(cross_check=False))

    def broken(self):
        raise ValueError("a prover bug")

    monkeypatch.setattr(check.ClaimDecision, "prepare", broken)
    verdict = prove_claim(TOY, "C", ProverSettings(cross_check=False))
    assert verdict.verdict == "error" and "a prover bug" in verdict.note


def test_a_deadline_child_leaves_ctrl_c_to_its_parent():
    # A terminal's Ctrl-C reaches the whole process group: the child goes on, the parent acts.
    def interrupted_then_answers():
        os.kill(os.getpid(), signal.SIGINT)
        return "answered"

    assert within_deadline(interrupted_then_answers, 30) == "answered"


def test_the_command_line_reports_a_disguised_ctrl_c_as_interrupted(monkeypatch, capsys):
    def interrupted(*args, **kwargs):
        raise _argument_error_from_a_ctrl_c()

    monkeypatch.setattr(cli_verify, "verify", interrupted)
    assert main(["verify", str(FIRST_ORDER)]) == 130
    assert "interrupted" in capsys.readouterr().err
