"""``dzsym bench --sweep-scaling`` on a tiny configuration: every figure is measured, none is made up."""

from __future__ import annotations

import math

import pytest

from dzsym.benchmarks.sweep_scaling import ScalingConfig, format_scaling, sweep_scaling
from dzsym.load import load_case

pytestmark = pytest.mark.simulation


def test_sweep_scaling_measures_every_figure():
    case = load_case("sato2005")
    config = ScalingConfig(draws=16, t_final=0.01, chunk=4, tasks=20, memory_draws=40, memory_t_final=0.01, repeats=1)
    results = sweep_scaling(case, "sato2005", config, progress=lambda message: None)
    for key, workers in (("local", 1), ("dask_1", 1), ("dask_2", 2)):
        entry = results[key]
        assert entry["draws"] == 16 and entry["workers"] == workers and entry["compiled_workers"] == workers
        assert entry["draws_per_second"] > 0 and len(entry["load_before"]) == 3
    assert math.isclose(results["scaling_1_to_2"],
                        results["dask_2"]["draws_per_second"] / results["dask_1"]["draws_per_second"])
    assert results["overhead"]["noop_ms_per_task"] > 0 and results["overhead"]["empty_chunk_ms_per_task"] > 0
    memory = results["memory"]
    assert memory["draws"] == 40 and memory["chunk_files"] == 8 and memory["peak_rss_mib"] > 50
    assert "scaling 1 -> 2 workers" in format_scaling(results)
