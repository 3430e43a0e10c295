"""A faulty serial line for tests: a pty in the middle that drops and flips bytes.

    host --(proxy.port)--> FaultyLine --(board_port)--> board

Each byte passing either way is dropped with probability `drop`, else has one random bit
flipped with probability `flip`. On top of that, `drop_host_frames(n, predicate)` drops the
next n whole host-to-board frames whose message matches (e.g. the next LASER off), so a test
can lose exactly the frame it is about.
"""
import os
import random
import select
import threading
import tty

from . import protocol as P


class FaultyLine:

    def __init__(self, board_port, drop=0.02, flip=0.02, seed=0):
        self.board_port = board_port
        self.drop = drop
        self.flip = flip
        self._rng = random.Random(seed)
        self._stop = threading.Event()
        self._thread = None
        self.port = None
        self.passed = self.dropped = self.flipped = 0
        self._lock = threading.Lock()
        self._frame_drops = []          # [remaining, predicate] for host-to-board frames
        self._host_partial = b''
        self.frames_dropped = 0

    def start(self):
        self._board = os.open(self.board_port, os.O_RDWR | os.O_NOCTTY)
        tty.setraw(self._board)
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)              # raw before the host opens it: no echo, no CR/LF games
        self.port = os.ttyname(self._slave)
        self._thread = threading.Thread(target=self._run, name='FaultyLine', daemon=True)
        self._thread.start()
        return self

    def _mangle(self, data):
        out = bytearray()
        for byte in data:
            r = self._rng.random()
            if r < self.drop:
                self.dropped += 1
                continue
            if r < self.drop + self.flip:
                byte ^= 1 << self._rng.randrange(8)
                self.flipped += 1
            self.passed += 1
            out.append(byte)
        return bytes(out)

    def drop_host_frames(self, count, predicate):
        """Drops the next `count` host-to-board frames whose decoded message satisfies
        predicate(message)."""
        with self._lock:
            self._frame_drops.append([count, predicate])

    def _host_frames(self, data):
        """Host-to-board bytes, less the frames chosen by drop_host_frames."""
        with self._lock:
            if not self._frame_drops and not self._host_partial:
                return data
            out = bytearray()
            chunks = (self._host_partial + data).split(b'\x00')
            self._host_partial = chunks.pop()          # no delimiter yet: wait for the rest
            for stuffed in chunks:
                if stuffed and self._chosen(stuffed):
                    self.frames_dropped += 1
                    continue
                out += stuffed + b'\x00'
            return bytes(out)

    def _chosen(self, stuffed):
        try:
            message = P.decode_body(stuffed).message
        except P.ProtocolError:
            return False
        for rule in self._frame_drops:
            if rule[0] > 0 and rule[1](message):
                rule[0] -= 1
                if rule[0] == 0:
                    self._frame_drops.remove(rule)
                return True
        return False

    def _run(self):
        peer = {self._master: self._board, self._board: self._master}
        while not self._stop.is_set():
            ready, _, _ = select.select(list(peer), [], [], 0.05)
            for fd in ready:
                try:
                    data = os.read(fd, 4096)
                    if fd == self._master:
                        data = self._host_frames(data)
                    if data:
                        os.write(peer[fd], self._mangle(data))
                except OSError:
                    # The board went away or the host closed: idle until stopped.
                    self._stop.wait(0.05)

    def stop(self):
        self._stop.set()
        if self._thread:
            self._thread.join(2.0)
        for fd in (self._master, self._slave, self._board):
            try:
                os.close(fd)
            except OSError:
                pass

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()
