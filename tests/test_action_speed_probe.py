"""results/action_speed_probe.py: the speed floor, what a perfect path leaves at a given speed."""
import importlib.util

import pytest

from conftest import REPO

spec = importlib.util.spec_from_file_location('action_speed_probe',
                                              REPO / 'results' / 'action_speed_probe.py')
probe = importlib.util.module_from_spec(spec)
spec.loader.exec_module(probe)


def test_the_floor_is_what_256_frames_cannot_cover_at_that_speed():
    # a pattern the servo covers in 256 frames, one in 128: at half its speed the first is
    # half covered, the second still fully
    assert probe.speed_floor(0.5, [256.0, 128.0]) == pytest.approx(0.25)
    assert probe.speed_floor(1.0, [256.0, 128.0]) == 0.0
    assert probe.speed_floor(0.0, [256.0, 128.0]) == 1.0


def test_the_servo_reference_is_its_fifteen_learned_patterns_at_tau_1():
    lengths = probe.servo_lengths()
    assert len(lengths) == 15 and all(0 < n <= 256 for n in lengths)
    assert probe.speed_floor(1.0, lengths) == 0.0
    assert 0.0 < probe.speed_floor(0.6, lengths) < 1.0
