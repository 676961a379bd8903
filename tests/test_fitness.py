"""The paper's Eq. 3 and its variants, on episodes with known base paths."""

import numpy as np
import pytest
from gaitbench_plugins.fitness import (
    FitnessConfig,
    salehi2018_forward,
    salehi2018_printed,
    speed,
)
from omegaconf import OmegaConf

from gaitbench.records import Episode

CFG = OmegaConf.structured(FitnessConfig)


def episode(xy, termination="timeout", cycle=0.96, end_time=None):
    """An episode whose base visited ``xy`` at t = 0, cycle, 2 cycle, ... (last at end_time)."""
    xy = np.asarray(xy, dtype=float)
    times = np.arange(len(xy)) * cycle
    if end_time is not None:
        times[-1] = end_time
    path = np.column_stack([times, xy, np.full(len(xy), 0.2)])
    return Episode(
        interval_xy=xy,
        interval_times=times,
        base_path=path,
        termination=termination,
        sim_seconds=float(times[-1]),
        wall_seconds=0.0,
        cycle_seconds=cycle,
        fall_time=float(times[-1]) if termination == "fell" else None,
    )


class TestEq3:
    def test_straight_walk_matches_hand_computed_sum(self):
        """A straight walk scores its distance over 1.70 m."""
        walk = episode([[0, 0], [0.1, 0], [0.25, 0], [0.4, 0]])
        assert salehi2018_forward(walk, CFG) == pytest.approx(0.4 / 1.70)

    def test_lateral_motion_is_penalised_per_interval(self):
        """Each interval scores sqrt(dx^2+dy^2) - |dy|, as Eq. 3 prints it."""
        walk = episode([[0, 0], [0.3, 0.04], [0.6, 0.0]])
        term = np.hypot(0.3, 0.04) - 0.04
        assert salehi2018_printed(walk, CFG) == pytest.approx(2 * term / 1.70)

    def test_forward_walk_scores_the_same_in_both_readings(self):
        """On a forward walk the printed and forward-signed readings agree."""
        walk = episode([[0, 0], [0.12, 0.01], [0.25, -0.01], [0.4, 0.0]])
        assert salehi2018_forward(walk, CFG) == pytest.approx(salehi2018_printed(walk, CFG))

    def test_backward_walk_scores_only_in_the_printed_reading(self):
        """Walking backwards earns Eq. 3 as printed but costs in the forward-signed reading."""
        back = episode([[0, 0], [-0.2, 0], [-0.4, 0]])
        assert salehi2018_printed(back, CFG) == pytest.approx(0.4 / 1.70)
        assert salehi2018_forward(back, CFG) == pytest.approx(-0.4 / 1.70)

    def test_fall_before_first_interval_scores_zero(self):
        """A fall inside the first two steps completes no interval: fitness 0."""
        fell = episode([[0, 0], [0.05, 0]], termination="fell", end_time=0.5)
        assert salehi2018_forward(fell, CFG) == 0.0

    def test_partial_interval_counts_at_goal_but_not_at_fall(self):
        """The last, partial interval counts when the goal ends it and not when a fall does."""
        xy = [[0, 0], [0.5, 0], [1.0, 0], [1.7, 0]]
        goal = episode(xy, termination="goal", end_time=2.5)
        fell = episode(xy, termination="fell", end_time=2.5)
        assert salehi2018_forward(goal, CFG) == pytest.approx(1.0)
        assert salehi2018_forward(fell, CFG) == pytest.approx(1.0 / 1.70)


class TestSpeedFitness:
    def test_faster_walk_scores_higher_past_the_goal_distance(self):
        """Unlike Eq. 3 (capped by the 1.70 m goal), a faster full-length walk scores more."""
        slow = episode([[0, 0]] + [[0.15 * i, 0] for i in range(1, 16)])
        fast = episode([[0, 0]] + [[0.25 * i, 0] for i in range(1, 16)])
        assert speed(fast, CFG) > speed(slow, CFG)

    def test_straight_walk_beats_equally_fast_drifting_one(self):
        """Sideways drift costs: same forward speed, the straight walk wins."""
        straight = episode([[0.2 * i, 0.0] for i in range(16)])
        drifting = episode([[0.2 * i, 0.05 * i] for i in range(16)])
        assert speed(straight, CFG) > speed(drifting, CFG)

    def test_walker_beats_a_faster_gait_that_falls(self):
        """Staying up for the whole episode is worth more than a fast lurch and a fall."""
        walker = episode([[0.12 * i, 0] for i in range(16)])
        faller = episode([[0.3 * i, 0] for i in range(8)], termination="fell", end_time=7 * 0.96)
        assert speed(walker, CFG) > speed(faller, CFG)
