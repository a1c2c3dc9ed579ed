"""A solver query held to a wall-clock deadline (:mod:`dzsym.prove.deadline`)."""

from __future__ import annotations

import time

import pytest

from dzsym.prove.deadline import DeadlineMissed, within_deadline


def test_the_value_comes_back_from_the_child():
    assert within_deadline(lambda: {"answer": 42}, 30) == {"answer": 42}


def test_a_call_past_its_deadline_is_ended_not_waited_for():
    started = time.perf_counter()
    with pytest.raises(DeadlineMissed, match="within 0.5 s"):
        within_deadline(lambda: time.sleep(60), 0.5)
    assert time.perf_counter() - started < 30  # killed at the deadline, not after the 60 s sleep


def test_an_error_in_the_call_comes_back_as_one_line():
    def fails():
        raise ValueError("no model")

    with pytest.raises(RuntimeError, match="ValueError: no model"):
        within_deadline(fails, 30)
