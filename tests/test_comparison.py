"""compare(): common grid, the exclusion of event instants, event-sequence agreement."""

import json
from dataclasses import replace

import numpy as np
import pytest
from leg_factory import SYS_H

from limbtwin import Scenario, compare, simulate
from limbtwin.trajectory import Event, Trajectory

SCENARIO = Scenario(theta1=0.0, theta2=0.0, omega1=0.0, omega2=0.0, duration=1.0, output_step=0.1)


def _trajectory(t, theta1, *, events=(), force=None, on_grid=None):
    """A hand-made trajectory: theta1 given, everything else zero (or ``force`` on F_hip)."""
    t = np.asarray(t, float)
    n = len(t)
    zeros = np.zeros((n, 2))
    theta = np.column_stack([theta1, np.zeros(n)])
    F_hip = zeros if force is None else np.column_stack([force, np.zeros(n)])
    return Trajectory(
        t=t, theta=theta, omega=zeros, alpha=zeros, F_hip=F_hip, F_knee=zeros,
        F_hip_local=zeros, F_knee_local=zeros, energy=np.zeros(n), mode=np.full(n, "free"),
        on_grid=np.ones(n, bool) if on_grid is None else on_grid,
        events=[Event(te, kind, np.zeros(4), np.zeros(4), {"knee": 0.0, "wall": 0.0})
                for te, kind in events],
        status="success", message="", leg=SYS_H, scenario=SCENARIO,
    )  # fmt: skip


def test_a_trajectory_equals_itself():
    tr = simulate(SYS_H, Scenario.default_swing(SYS_H, duration=1.0))
    c = compare(tr, tr)
    assert c.events_agree and c.max_event_dt == 0 and c.samples == int(tr.on_grid.sum())
    for name in ("max_abs_dtheta", "max_abs_domega", "max_abs_dalpha", "max_abs_dF_hip",
                 "max_abs_dF_knee"):  # fmt: skip
        assert getattr(c, name) == 0
    document = json.loads(json.dumps(c.to_dict()))
    assert document["events_agree"] is True and "agree" in document["message"]


def test_only_common_grid_times_are_compared():
    t = np.arange(11) * 0.1
    a = _trajectory(t, t)
    b = _trajectory(t[::2], 2 * t[::2])  # a coarser grid: every other time of a
    c = compare(a, b)
    assert c.samples == 6
    assert c.max_abs_dtheta == pytest.approx(1.0)
    with pytest.raises(ValueError, match="share no output time"):
        compare(a, _trajectory(t + 0.05, t))


def test_samples_between_a_pair_of_event_times_are_excluded_for_jumping_quantities():
    t = np.arange(11) * 0.1
    # the same event at 0.295 and 0.305: the sample at 0.3 sees the two sides of a jump
    force_a = np.where(t < 0.295, 0.0, 10.0)
    force_b = np.where(t < 0.305, 0.0, 10.0)
    a = _trajectory(t, t, events=[(0.295, "wall_impact")], force=force_a)
    b = _trajectory(t, t, events=[(0.305, "wall_impact")], force=force_b)
    c = compare(a, b)
    assert c.events_agree and c.max_event_dt == pytest.approx(0.01)
    assert c.excluded_samples == 1 and c.max_abs_dF_hip == 0
    # without the event logs nothing is excluded and the jump shows
    plain = compare(replace(a, events=[]), replace(b, events=[]))
    assert plain.max_abs_dF_hip == 10 and plain.excluded_samples == 0


def test_event_sequences_that_differ_are_reported():
    t = np.arange(11) * 0.1
    a = _trajectory(t, t, events=[(0.2, "knee_lock"), (0.5, "knee_unlock")])
    b = _trajectory(t, t, events=[(0.2, "knee_lock"), (0.5, "wall_impact"), (0.7, "wall_release")])
    c = compare(a, b)
    assert not c.events_agree
    assert c.event_time_differences == [0.0, 0.0]
    assert "differ" in c.message and "event 1" in c.message
    assert c.excluded_samples == 3  # samples at 0.2, 0.5 (pairs) and 0.7 (unpaired)
