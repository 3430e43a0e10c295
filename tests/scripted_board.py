"""A pty peer speaking the board protocol from Python, for faults the emulator cannot show
(another protocol version, NaN telemetry, a laser stuck on). Holds no tests."""
import os
import select
import threading
import tty

from rlp_driver_pkg import protocol as P


class ScriptedBoard:
    """A pty peer speaking the protocol from Python: answers HELLO as a board of protocol
    `version` would and, once greeted, sends TELEMETRY with `positions` and `laser` every
    20 ms (its watchdog trip count `watchdog_trips`); `received` lists the messages it got."""

    def __init__(self, version=P.PROTOCOL_VERSION, positions=None, laser=False):
        self.version, self.positions, self.laser = version, positions, laser
        self.watchdog_trips = 0
        self.received = []
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        self.port = os.ttyname(self.slave)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _hello_reply(self):
        if self.version != P.PROTOCOL_VERSION:
            return P.encode_frame(P.Heartbeat(), 0, version=self.version)
        limits = [P.JointLimit(-1.5, 1.5, 3.0), P.JointLimit(-1.0, 0.75, 3.0)]
        return P.encode_frame(P.HelloReply(P.PROTOCOL_VERSION, (1, 1, 0), 20, 200, limits), 0)

    def _run(self):
        decoder = P.StreamDecoder()
        greeted, seq = False, 1
        while not self._stop.is_set():
            if select.select([self.master], [], [], 0.02)[0]:
                for frame in decoder.feed(os.read(self.master, 1024)):
                    self.received.append(frame.message)
                    if frame.type == P.HELLO:
                        os.write(self.master, self._hello_reply())
                        greeted = True
            if greeted and self.positions is not None:
                t = P.Telemetry(0, list(self.positions), [0.0] * len(self.positions), self.laser, 0, 0,
                                watchdog_trips=self.watchdog_trips)
                os.write(self.master, P.encode_frame(t, seq % 256))
                seq += 1

    def stop(self):
        self._stop.set()
        self._thread.join(2.0)
        os.close(self.master)
        os.close(self.slave)
