"""LOS guidance: cross-track geometry, segment switching, final stop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from auvkit.errors import ConfigError
from auvkit.guidance.los import LOSGuidance
from auvkit.guidance.waypoints import O_INDEX, O_PSI, O_THETA, O_UD
from auvkit.sim.state import make_state


def _x(pos, att=(0.0, 0.0, 0.0)):
    return make_state(pos, att)


def test_on_the_path_it_follows_the_path_direction():
    g = LOSGuidance([[10.0, 0, 0]], start=[0, 0, 0], lookahead=2.0)
    out = g.reference(_x([3.0, 0, 0]))
    assert out[O_PSI] == pytest.approx(0.0) and out[O_THETA] == pytest.approx(0.0)
    assert out[O_UD] == pytest.approx(0.6)


def test_cross_track_error_steers_back_with_lookahead():
    g = LOSGuidance([[10.0, 0, 0]], start=[0, 0, 0], lookahead=2.0)
    out = g.reference(_x([3.0, 2.0, 0]))  # 2 m to starboard: turn to port by atan(2/2)
    assert out[O_PSI] == pytest.approx(-math.pi / 4)
    out = g.reference(_x([3.0, 0.0, 2.0]))  # 2 m below the path: pitch up by 45 deg (capped)
    assert out[O_THETA] == pytest.approx(math.pi / 4)


def test_inclined_path_elevation_follows_ned_sign():
    # path climbing (z decreasing) at 45 deg
    g = LOSGuidance([[10.0, 0, -10.0]], start=[0, 0, 0], theta_max=math.radians(80))
    out = g.reference(_x([5.0, 0, -5.0]))
    assert out[O_THETA] == pytest.approx(math.pi / 4)
    ps = math.radians(30)
    g = LOSGuidance([[10 * math.cos(ps), 10 * math.sin(ps), 0.0]], start=[0, 0, 0])
    assert g.reference(_x([1.0, 0.0, 0.0]))[O_PSI] > ps  # left of the path: steer to starboard


def test_segments_switch_without_slowing_and_stop_at_the_end():
    g = LOSGuidance([[5.0, 0, 0], [5.0, 5.0, 0]], start=[0, 0, 0], acceptance_radius=0.5, k=0.2)
    assert g.reference(_x([4.0, 0, 0]))[O_INDEX] == 0
    out = g.reference(_x([5.1, 0.1, 0], (0, 0, math.pi / 2)))  # passed the first waypoint
    assert out[O_INDEX] == 1
    assert out[O_UD] == pytest.approx(min(0.6, 0.2 * np.hypot(0.1, 4.9)), rel=2e-2)
    out = g.reference(_x([5.0, 4.7, 0], (0, 0, math.pi / 2)))
    assert g.done and out[O_UD] == 0.0 and out[O_PSI] == pytest.approx(math.pi / 2)


def test_bad_input():
    with pytest.raises(ConfigError, match="coincides"):
        LOSGuidance([[0.0, 0, 0]], start=[0, 0, 0])
    with pytest.raises(ConfigError, match="lookahead"):
        LOSGuidance([[1.0, 0, 0]], start=[0, 0, 0], lookahead=0.0)
    with pytest.raises(ConfigError, match="start"):
        LOSGuidance([[1.0, 0, 0]], start=[0, float("nan"), 0])


def test_start_defaults_to_the_first_position():
    g = LOSGuidance([[10.0, 0, 0]], start=None)
    out = g.reference(_x([0.0, 3.0, 0]))  # the path runs from (0, 3, 0) to (10, 0, 0)
    assert out[O_PSI] == pytest.approx(math.atan2(-3.0, 10.0))
    np.testing.assert_allclose(g.path[0], [0.0, 3.0, 0.0])
    g.reset()
    assert g.path is None


def test_final_waypoint_missed_along_the_track_turns_back():
    g = LOSGuidance([[10.0, 0, 0]], start=[0, 0, 0], lookahead=2.0, acceptance_radius=0.5)
    out = g.reference(_x([10.5, 0.6, 0.0]))  # past the end, 0.78 m away: home on it
    assert not g.done
    assert out[O_PSI] == pytest.approx(math.atan2(-0.6, -0.5))
    assert out[O_UD] == 0.0  # it points away: turn first
