"""The host end of the serial link: a pyserial port speaking protocol.py's frames."""
import select
import time

import serial

from . import protocol


class LinkError(RuntimeError):
    """The port could not be opened, went away, or the board did not answer."""


class VersionMismatch(LinkError):
    """The board speaks another protocol version."""


class BoardLink:
    """One open serial port. Not thread-safe; use it from one thread."""

    def __init__(self, port, baud=115200):
        self.port = port
        self.baud = baud
        self.decoder = protocol.StreamDecoder()
        self._serial = None
        self._seq = 0

    @property
    def is_open(self):
        return self._serial is not None

    def open(self):
        try:
            self._serial = serial.Serial(self.port, self.baud, timeout=0, write_timeout=0.5)
            self._serial.reset_input_buffer()       # drop whatever queued up while nobody listened
            self._serial.write(b'\x00')             # and end any half frame at the board
        except (serial.SerialException, OSError, ValueError) as e:
            self._serial = None
            raise LinkError(f'cannot open {self.port}: {e}') from None
        self.decoder = protocol.StreamDecoder()
        return self

    def close(self):
        if self._serial is not None:
            try:
                self._serial.close()
            except (serial.SerialException, OSError):
                pass
            self._serial = None

    def fileno(self):
        return self._serial.fileno()

    def send(self, message):
        """Sends one message; returns the sequence number it went out with."""
        if self._serial is None:
            raise LinkError('link is not open')
        seq = self._seq
        self._seq = (self._seq + 1) & 0xFF
        try:
            self._serial.write(protocol.encode_frame(message, seq))
        except (serial.SerialException, OSError) as e:
            self.close()
            raise LinkError(f'{self.port}: write failed: {e}') from None
        return seq

    def read(self, timeout=0.0):
        """The frames that arrived, waiting up to `timeout` seconds for the first bytes."""
        if self._serial is None:
            raise LinkError('link is not open')
        try:
            if timeout > 0 and not self._serial.in_waiting:
                select.select([self._serial.fileno()], [], [], timeout)
            data = self._serial.read(4096)
        except (serial.SerialException, OSError) as e:
            self.close()
            raise LinkError(f'{self.port}: link lost: {e}') from None
        return self.decoder.feed(data)

    def wait_for(self, predicate, timeout):
        """Reads until a frame satisfies `predicate`; returns it, or None at the deadline."""
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            for frame in self.read(min(left, 0.05)):
                if predicate(frame):
                    return frame

    def handshake(self, timeout=1.0, attempts=3):
        """HELLO until HELLO_REPLY; returns it. Raises VersionMismatch or LinkError."""
        def answer(frame):
            return frame.type == protocol.HELLO_REPLY or (
                frame.type == protocol.ERROR and frame.version != protocol.PROTOCOL_VERSION)

        for _ in range(attempts):
            self.send(protocol.Hello())
            frame = self.wait_for(answer, timeout / attempts)
            if frame is None:
                continue
            if frame.version != protocol.PROTOCOL_VERSION:
                raise VersionMismatch(f'board on {self.port} speaks protocol version {frame.version}, '
                                      f'this driver speaks {protocol.PROTOCOL_VERSION}')
            reply = frame.message
            if reply.protocol_version != protocol.PROTOCOL_VERSION:
                raise VersionMismatch(f'board on {self.port} reports protocol version '
                                      f'{reply.protocol_version}, this driver speaks '
                                      f'{protocol.PROTOCOL_VERSION}')
            return reply
        raise LinkError(f'no handshake reply from {self.port} within {timeout:.1f} s')

    def __enter__(self):
        return self.open()

    def __exit__(self, *exc):
        self.close()
