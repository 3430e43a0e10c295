"""LaserGate, the host side of the laser safety rule, on a virtual clock (no ROS, no timing).

The rule (docs/safety.md): the beam is off no later than 250 ms after the last valid joint
command; the gate trips at 200 ms, a 50 ms margin for the line and the board.
"""
import pytest

from rlp_driver_pkg.laser_gate import LaserGate

PERIOD = 0.05                     # policy_node's commands: 20 Hz


def lit_episode(gate, last):
    """Commands and laser true at 20 Hz from 0 to `last` s; returns the frames sent."""
    frames = []
    for i in range(round(last / PERIOD) + 1):
        gate.command(i * PERIOD)
        gate.request(True, i * PERIOD)
        frames.append(gate.step(i * PERIOD))
    return frames


def test_laser_true_alone_never_lights_the_beam():
    gate = LaserGate()
    sent = []
    for i in range(100):
        t = i * PERIOD
        gate.request(True, t)
        sent.append(gate.step(t))
        assert not gate.wanted(t)
    assert True not in sent and sent[0] is False     # the one frame sent: off


def test_fresh_commands_and_a_request_light_it_in_either_order():
    gate = LaserGate()
    gate.command(0.0)
    gate.request(True, 0.0)
    assert gate.step(0.0) is True
    gate = LaserGate()
    gate.request(True, 0.0)                 # the request may arrive before the command
    assert gate.step(0.0) is False
    gate.command(0.01)
    assert gate.step(0.01) is True


@pytest.mark.parametrize('last', [0.0, 1.0])
def test_watchdog_trips_200_ms_after_the_last_command(last):
    gate = LaserGate()
    assert lit_episode(gate, last)[0] is True
    assert gate.step(last + 0.199) is None and gate.wanted(last + 0.199)
    assert gate.step(last + 0.200 + 1e-9) is False and gate.trips == 1
    # Laser requests go on (a policy whose commands are rejected upstream): still off.
    for k in range(1, 20):
        gate.request(True, last + 0.2 + k * PERIOD)
        assert gate.step(last + 0.2 + k * PERIOD) is None
        assert not gate.wanted(last + 0.2 + k * PERIOD)


def test_commands_alone_do_not_relight_after_a_trip():
    gate = LaserGate()
    lit_episode(gate, 0.5)
    gate.step(1.0)
    assert gate.trips == 1
    for k in range(10):
        gate.command(1.0 + k * PERIOD)
        assert gate.step(1.0 + k * PERIOD) is None and not gate.wanted(1.0 + k * PERIOD)
    gate.request(True, 1.5)
    assert gate.step(1.5) is True


def test_a_request_that_no_command_follows_within_a_period_lapses():
    gate = LaserGate()
    gate.request(True, 1.0)
    assert gate.step(1.0) is False                      # no fresh command: off
    gate.command(1.199)                                 # within the period: it lights
    assert gate.step(1.199) is True and gate.trips == 0
    gate = LaserGate()
    gate.request(True, 1.0)
    gate.step(1.0)
    assert gate.step(1.2 + 1e-9) is None and not gate.requested     # lapsed, not a trip
    gate.command(1.21)                                  # a command after it: still off
    assert gate.step(1.21) is None and not gate.wanted(1.21) and gate.trips == 0
    gate.request(True, 1.25)                            # until a new request
    assert gate.step(1.25) is True


def test_a_rejected_command_switches_it_off_at_once():
    gate = LaserGate()
    lit_episode(gate, 0.5)
    gate.reject()
    assert gate.step(0.5) is False
    gate.request(True, 0.55)                # laser true keeps coming, commands are bad
    assert gate.step(0.55) is None and not gate.wanted(0.55)
    gate.command(0.6)                       # a valid command and a new request relight it
    gate.request(True, 0.6)
    assert gate.step(0.6) is True


def test_a_lost_off_frame_is_resent_until_the_board_agrees():
    gate = LaserGate()
    lit_episode(gate, 0.5)
    gate.telemetry(True)
    gate.request(False, 0.5)
    assert gate.step(0.5) is False          # this frame is lost on the line
    gate.command(0.52)
    gate.telemetry(True)
    assert gate.step(0.52) is None          # too soon to tell: the frame may be in flight
    gate.telemetry(True)
    assert gate.step(0.54) is False and gate.resends == 1
    gate.telemetry(False)
    for t in (0.58, 0.7, 0.9):
        gate.command(t)
        assert gate.step(t) is None
    assert gate.resends == 1 and gate.fault is None


def test_a_board_stuck_on_is_a_fault_and_joint_targets_are_withheld():
    gate = LaserGate()
    lit_episode(gate, 0.5)
    gate.request(False, 0.5)
    gate.step(0.5)
    t = 0.5
    while t < 1.2:                          # the board ignores every LASER off
        gate.telemetry(True)
        gate.step(t)
        t += 0.02
    assert gate.holding and gate.mismatch_faults == 1 and 'withheld' in gate.fault
    assert gate.resends >= 10
    gate.telemetry(False)              # its own watchdog switched it off
    gate.step(1.2)
    assert not gate.holding and gate.mismatch_faults == 1


def test_a_board_that_keeps_refusing_the_beam_drops_the_request():
    gate = LaserGate()
    t = 0.0
    while t < 0.7:
        gate.command(t)
        gate.telemetry(False)
        if t == 0.0:
            gate.request(True, t)
        gate.step(t)
        t += 0.02
    assert not gate.requested and gate.mismatch_faults == 1
    assert 'still off' in gate.last_fault and not gate.holding


def test_reset_forgets_everything_and_sends_off():
    gate = LaserGate()
    lit_episode(gate, 0.5)
    gate.reset()
    assert gate.step(0.5) is False and not gate.wanted(0.5)


def test_bad_periods_are_refused():
    with pytest.raises(ValueError):
        LaserGate(watchdog_s=0.0)
