"""The host side of the laser safety rule (docs/safety.md), on an explicit clock, no ROS.

The rule: the laser may be on only while valid joint commands keep arriving within the
watchdog period. /rlp/laser true is a request, not a command: it lights the beam only while
the joint commands are fresh, and a request that is not followed by a command within one
period expires. A watchdog trip or a bad command cancels the request; after that, only a new
request after fresh commands lights the beam again (as on the board, PROTOCOL.md section 3).

LaserGate also reconciles with the board: it says which LASER frame to send when the wanted
state changes, and resends (at most every `resend_s`) while the board's telemetry shows the
other state, since a frame can be lost on the line. A board whose laser is still on
`mismatch_s` after the host wanted it off is a fault: the driver then withholds joint
targets, so the board's own watchdog switches the beam off, until the board reports it off.
"""
import math

from rlp_description.commands import WATCHDOG_S

RESEND_S = 0.04           # two telemetry periods: time for a LASER frame to show in telemetry
MISMATCH_S = 0.5


class LaserGate:

    def __init__(self, watchdog_s=WATCHDOG_S, resend_s=RESEND_S, mismatch_s=MISMATCH_S):
        if not watchdog_s > 0 or not resend_s > 0 or not mismatch_s > 0:
            raise ValueError('watchdog, resend and mismatch periods must be > 0')
        self.watchdog_s, self.resend_s, self.mismatch_s = watchdog_s, resend_s, mismatch_s
        self.trips = self.resends = self.mismatch_faults = 0
        self.last_fault, self.last_fault_at = None, -math.inf     # for diagnostics
        self.reset()

    def reset(self):
        """A (re)connected board: nothing requested, nothing known, off until asked again."""
        self.requested = False
        self.requested_at = -math.inf
        self.last_command = -math.inf
        self.lit = False            # wanted on at the last step
        self.sent = None            # the last LASER frame sent (None: none yet)
        self.sent_at = -math.inf
        self.board = None           # the board's laser bit in its latest telemetry
        self.mismatch_since = None
        self.fault = None           # why the board's laser is on against us, while it is

    # ---- events ------------------------------------------------------------------------
    def command(self, now):
        """A valid joint command went to the board."""
        self.last_command = now

    def reject(self):
        """A bad joint command: off now, until a valid command and a new request."""
        self.requested = False
        self.last_command = -math.inf

    def request(self, on, now):
        """/rlp/laser."""
        self.requested = bool(on)
        self.requested_at = now

    def telemetry(self, laser_on):
        """The board's laser bit from a telemetry frame."""
        self.board = bool(laser_on)

    # ---- state -------------------------------------------------------------------------
    def armed(self, now):
        return now - self.last_command < self.watchdog_s

    def wanted(self, now):
        return self.requested and self.armed(now)

    @property
    def holding(self):
        """True while joint targets must not go out (the board's laser is on against us)."""
        return self.fault is not None

    def step(self, now):
        """Updates the state; returns the LASER frame to send now (True / False) or None."""
        if self.requested and not self.armed(now):
            if self.lit:                    # lit, and the commands stopped: a trip
                self.requested = False
                self.trips += 1
            elif now - self.requested_at >= self.watchdog_s:
                self.requested = False      # a request that no command followed
        want = self.lit = self.wanted(now)
        self._track_mismatch(want, now)
        if self.sent is not want:
            return self._send(want, now)
        if self.board is not None and self.board != want and now - self.sent_at >= self.resend_s:
            self.resends += 1
            return self._send(want, now)
        return None

    def _send(self, on, now):
        self.sent, self.sent_at = on, now
        return on

    def _track_mismatch(self, want, now):
        if self.board is None or self.board == want:
            self.mismatch_since = None
            if not self.board:
                self.fault = None
            return
        if self.mismatch_since is None:
            self.mismatch_since = now
        if now - self.mismatch_since < self.mismatch_s:
            return
        if self.board and self.fault is None:
            self.fault = (f'board laser still on {self.mismatch_s * 1000:.0f} ms after the host '
                          'switched it off: joint targets withheld until the board reports it off')
            self._faulted(self.fault, now)
        elif not self.board:
            # The board keeps refusing the beam (e.g. its watchdog tripped while ours did not):
            # give up the request; a new /rlp/laser true after fresh commands asks again.
            self.requested = False
            self.mismatch_since = None
            self._faulted(f'board laser still off {self.mismatch_s * 1000:.0f} ms after the host '
                          'asked for it: request dropped', now)

    def _faulted(self, message, now):
        self.mismatch_faults += 1
        self.last_fault, self.last_fault_at = message, now
