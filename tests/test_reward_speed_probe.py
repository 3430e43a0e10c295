"""results/reward_speed_probe.py: the servo slowed down, and what each reward pays for it."""
import importlib.util
from types import SimpleNamespace

import numpy as np
import pytest

from conftest import REPO

spec = importlib.util.spec_from_file_location('reward_speed_probe',
                                              REPO / 'results' / 'reward_speed_probe.py')
probe = importlib.util.module_from_spec(spec)
spec.loader.exec_module(probe)


def test_each_ablation_pays_its_own_terms_of_the_recorded_step():
    step = SimpleNamespace(r_p=np.array([0.5, 0.0]), r_c=np.array([1.0, 0.0]),
                           r_m=np.array([0.2, 1.0]), penalty=np.array([0.0, -1.0]))
    assert probe.step_rewards(step, 'pr') == pytest.approx([0.5, -1.0])
    assert probe.step_rewards(step, 'pr_cb') == pytest.approx([0.7 * 0.5 + 0.3, -1.0])
    assert probe.step_rewards(step, 'pr_cb_ms') == pytest.approx(
        [0.7 * 0.5 + 0.15 + 0.15 * 0.2, 0.15 - 1.0])


def test_the_slowed_servo_moves_the_dot_slower_and_leaves_more():
    patterns = ('circle', 'diamond')
    slow = probe.trace(0.4, episodes=1, patterns=patterns, max_steps=60)
    full = probe.trace(1.0, episodes=1, patterns=patterns, max_steps=60)
    ratio = slow['speed'] / full['speed']
    assert np.all((0.2 < ratio) & (ratio < 0.7)), ratio
    assert np.all(slow['remaining'] > full['remaining'])
    # pr pays r_p alone, at most 1 a frame: its discounted return is at most the
    # discounted sum of 60 ones
    for run in (slow, full):
        assert np.all(run['length'] == 60)
        assert np.all(run['return_pr'] <= (1 - probe.GAMMA ** 60) / (1 - probe.GAMMA))
        assert np.all(run['return_pr_cb_ms'] > 0)
