"""The simulated laser under the board's safety rule (docs/safety.md), on the frame clock.

The board's 200 ms watchdog is counted in simulated frames, so it holds at any `rate`: a
command answering frame n keeps the laser on in frames n+1 .. n+3, frame n+4 is dark. A
request that no command follows within the period expires; a trip or a bad command cancels
the request until a new one follows fresh commands. No ROS: sim_node calls it.
"""
import math

from rlp_description.commands import WATCHDOG_S

FRAME_S = 0.05           # simulated time per frame (20 Hz control)
WATCHDOG_FRAMES = round(WATCHDOG_S / FRAME_S)      # 4


class SimLaser:

    def __init__(self):
        self.watchdog_trips = 0
        self.last_command = -math.inf          # the frame a valid command answered
        self.reset()

    def reset(self):
        """A new episode: off, nothing requested."""
        self.requested = False
        self.requested_at = -math.inf          # in frames, like last_command
        self.lit = False                       # the laser in the last frame

    def request(self, on, frame):
        self.requested, self.requested_at = bool(on), frame

    def command(self, frame):
        """A valid joint command answering `frame` (one answering an older frame than the last
        command's, out of order, keeps the newer one's)."""
        self.last_command = max(self.last_command, frame)

    def reject(self):
        """A bad joint command: off until fresh commands and a new request."""
        self.requested = False
        self.last_command = -math.inf

    def next_frame(self, frame):
        """Whether the laser is on in the frame after `frame` (a trip counts in watchdog_trips)."""
        now = frame + 1
        armed = now - self.last_command < WATCHDOG_FRAMES
        if self.requested and not armed:
            if self.lit:
                self.requested = False
                self.watchdog_trips += 1
            elif now - self.requested_at >= WATCHDOG_FRAMES:
                self.requested = False
        self.lit = self.requested and armed
        return self.lit
