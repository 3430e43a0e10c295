"""`ros2 topic hz`'s rate window on arrival times given by the test (no clock, no timing)."""
import math

import pytest

from rlp_ros2cli.verbs.topic_hz import RateWindow

S = 1_000_000_000  # ns


def test_reports_the_rate_and_spread_of_the_intervals_once_a_second_of_messages():
    window = RateWindow(window_size=100)
    arrivals = [0, 100_000_000, 300_000_000, 400_000_000, 600_000_000]
    for t in arrivals:
        window.add(t)
    assert window.report() is None  # the first call only marks where the next second starts
    for t in (800_000_000, 1_000_000_000, 1_500_000_000):
        window.add(t)
        assert window.report() is None  # under a second of messages since the mark
    window.add(1_700_000_000)
    rate, low, high, std_dev, n = window.report()
    intervals = [0.1, 0.2, 0.1, 0.2, 0.2, 0.2, 0.5, 0.2]
    mean = sum(intervals) / len(intervals)
    assert n == len(intervals)
    assert rate == pytest.approx(1 / mean)
    assert (low, high) == (pytest.approx(0.1), pytest.approx(0.5))
    assert std_dev == pytest.approx(math.sqrt(sum((x - mean) ** 2 for x in intervals) / 8))
    assert window.report() is None  # nothing new since


def test_the_window_keeps_only_the_last_intervals_and_a_clock_reset_restarts_it():
    window = RateWindow(window_size=3)
    for i in range(10, 16):  # five intervals of 1 s, then two of 0.5 s
        window.add(i * S)
    window.add(15 * S + S // 2)
    window.add(16 * S)
    assert window.times == [S, S // 2, S // 2]
    # a clock before the first message (a simulation restarted, as ros2cli's hz takes it):
    # start over from this message
    window.add(2 * S)
    assert window.times == [] and window.report() is None
    window.add(3 * S)
    assert window.times == [S]


def test_a_clock_back_to_mid_window_restarts_the_window_and_its_reports():
    window = RateWindow(window_size=10)
    for t in (10 * S, 11 * S, 12 * S, 13 * S):
        window.add(t)
    window.report()
    window.add(14 * S)
    assert window.report() is not None
    window.add(11 * S + S // 2)  # after the first message, before the last: no negative interval
    assert window.times == []
    for t in (12 * S, 12 * S + S // 2, 13 * S, 14 * S):
        window.add(t)
    window.report()  # marks the new second
    window.add(15 * S)
    rate, low, high, _, n = window.report()  # not held until the old 15 s comes round again
    assert (n, low, high) == (5, pytest.approx(0.5), pytest.approx(1.0))
    assert rate == pytest.approx(5 / 3.5)


def test_no_report_before_two_messages():
    window = RateWindow(window_size=10)
    assert window.report() is None
    window.add(5 * S)
    assert window.report() is None
