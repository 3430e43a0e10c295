"""SimLaser (sim_laser.py): the board's laser rule on sim_node's frame clock, without ROS."""
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / 'rlp_sim_pkg'))

from rlp_description.commands import WATCHDOG_S  # noqa: E402
from rlp_sim_pkg.sim_laser import FRAME_S, WATCHDOG_FRAMES, SimLaser  # noqa: E402


def lit_frames(laser, first, last):
    return [laser.next_frame(f) for f in range(first, last)]


def test_the_watchdog_is_the_boards_period_in_frames():
    assert WATCHDOG_FRAMES == 4 and WATCHDOG_FRAMES * FRAME_S == WATCHDOG_S


def test_a_command_keeps_the_laser_lit_three_frames_then_it_trips():
    laser = SimLaser()
    laser.request(True, 0)
    laser.command(0)                      # answers frame 0: lit in frames 1 .. 3
    assert lit_frames(laser, 0, 6) == [True, True, True, False, False, False]
    assert laser.watchdog_trips == 1 and not laser.requested
    laser.command(6)                      # fresh commands alone do not relight it
    assert not laser.next_frame(6)
    laser.request(True, 7)                # a new request after them does
    assert laser.next_frame(7)


def test_no_request_or_a_bad_command_keeps_it_dark():
    laser = SimLaser()
    laser.command(0)
    assert not any(lit_frames(laser, 0, 3))                  # commands without a request
    laser.request(True, 3)
    laser.command(3)
    assert laser.next_frame(3)
    laser.reject()                                           # a bad command: off at once
    assert not any(lit_frames(laser, 4, 8)) and laser.watchdog_trips == 0


def test_a_request_no_command_follows_expires():
    laser = SimLaser()
    laser.request(True, 0)
    lit_frames(laser, 0, WATCHDOG_FRAMES)
    assert not laser.requested
    laser.command(WATCHDOG_FRAMES)        # too late for that request
    assert not laser.next_frame(WATCHDOG_FRAMES) and laser.watchdog_trips == 0
