"""Your own property tests of your own law, in your own pytest suite, with dzsym.testing (docs/TOUR.md).

Run it with ``python -m pytest docs/examples/test_first_order.py``. The strategies draw what the
case declares: a dead zone inside its known bounds (equal slopes), initial states in its box and
estimates in their sets; ``check_case`` checks the properties the case claims.
"""

from pathlib import Path

from hypothesis import given, note, settings

from dzsym import case_draws, check_case, dead_zones, load_case, simulate

CASE = load_case(str(Path(__file__).with_name("first_order.py")))


@settings(max_examples=5, deadline=None, derandomize=True, database=None)
@given(draw=case_draws(CASE))
def test_claimed_properties_hold_over_random_dead_zones(draw):
    note(draw.describe())
    run = simulate(CASE.loop, t_final=CASE.horizons.check, dt=CASE.horizons.dt,
                   parameters=draw.parameters, initial_state=draw.initial_state, compiled=False)
    for result in check_case(CASE, run).values():
        assert result.holds, str(result)


@settings(max_examples=20, deadline=None, derandomize=True, database=None)
@given(zone=dead_zones(bounds=CASE.bounds, equal_slopes=False))
def test_the_drawn_dead_zones_lie_inside_the_declared_bounds(zone):
    assert CASE.bounds.b_r[0] <= zone.b_r <= CASE.bounds.b_r[1]
    assert CASE.bounds.b_l[0] <= zone.b_l <= CASE.bounds.b_l[1]
    assert CASE.bounds.m[0] <= min(zone.m_r, zone.m_l) <= max(zone.m_r, zone.m_l) <= CASE.bounds.m[1]
