"""Plain little-endian CDR (XCDR1), the serialization of ROS 2 messages: a writer and a reader.

After the 4-byte encapsulation header, each primitive is aligned to its size (8 at most)
relative to the payload's start; a string is its length with the NUL (uint32), its bytes and
the NUL; a sequence is its count (uint32) and its elements; a fixed array its elements alone.
Only what `wire` needs: 32-bit integers, float64 and strings. Pure Python and numpy.
"""

import struct
from typing import Sequence

import numpy as np

#: CDR, little endian, no options: the serialized payload's first four bytes.
ENCAPSULATION = b'\x00\x01\x00\x00'

I32_U32 = struct.Struct('<iI')
U32 = struct.Struct('<I')
F64x3 = struct.Struct('<3d')
F64x4 = struct.Struct('<4d')
F64x6 = struct.Struct('<6d')


def string_cdr(text: str) -> bytes:
    """Return a CDR string from a 4-aligned position, padded to the next one."""
    data = text.encode('utf-8') + b'\x00'
    return U32.pack(len(data)) + data + b'\x00' * (-len(data) % 4)


def strings_cdr(texts: Sequence[str]) -> bytes:
    """Return a CDR sequence of strings (from any 4-aligned position: every part is 4-aligned)."""
    return U32.pack(len(texts)) + b''.join(string_cdr(t) for t in texts)


class Writer:
    """Appends CDR fields to `buf`, aligned relative to the payload's start."""

    __slots__ = ('buf',)

    def __init__(self):
        """Start with the encapsulation header."""
        self.buf = bytearray(ENCAPSULATION)

    def align(self, n: int) -> None:
        """Pad with zeros to a multiple of `n` bytes into the payload."""
        pad = -(len(self.buf) - 4) % n
        if pad:
            self.buf += b'\x00' * pad

    def stamp(self, t_ns: int) -> None:
        """Append a builtin_interfaces/Time of `t_ns` (int32 sec, uint32 nanosec)."""
        self.align(4)
        self.buf += I32_U32.pack(t_ns // 1_000_000_000, t_ns % 1_000_000_000)

    def raw(self, data: bytes, alignment: int) -> None:
        """Append bytes already in CDR (e.g. `string_cdr`'s) at `alignment`."""
        self.align(alignment)
        self.buf += data

    def doubles(self, values) -> None:
        """Append a float64 sequence: its count, then the values 8-aligned."""
        values = np.asarray(values, dtype='<f8').ravel()
        self.align(4)
        self.buf += U32.pack(values.size)
        if values.size:
            self.align(8)
            self.buf += values.tobytes()

    def packed(self, fmt: struct.Struct, *values) -> None:
        """Append float64 fields packed by `fmt` (8-aligned)."""
        self.align(8)
        self.buf += fmt.pack(*values)


class Reader:
    """Reads CDR fields from bytes, aligned relative to the payload's start.

    Raises ValueError (or struct.error, UnicodeDecodeError) on bytes it cannot read.
    """

    __slots__ = ('data', 'pos')

    def __init__(self, data: bytes):
        """Read `data`, which must start with `ENCAPSULATION`."""
        if data[:4] != ENCAPSULATION:
            raise ValueError('not little-endian plain CDR')
        self.data, self.pos = data, 4

    def align(self, n: int) -> None:
        """Skip the padding to a multiple of `n` bytes into the payload."""
        self.pos += -(self.pos - 4) % n

    def u32(self) -> int:
        """Read a uint32."""
        self.align(4)
        (value,) = U32.unpack_from(self.data, self.pos)
        self.pos += 4
        return value

    def stamp(self):
        """Read a builtin_interfaces/Time as (sec, nanosec)."""
        self.align(4)
        value = I32_U32.unpack_from(self.data, self.pos)
        self.pos += 8
        return value

    def string(self) -> str:
        """Read a UTF-8 string and its NUL."""
        n = self.u32()
        end = self.pos + n
        if n == 0 or end > len(self.data) or self.data[end - 1] != 0:
            raise ValueError('a malformed string')
        text = self.data[self.pos:end - 1].decode('utf-8')
        self.pos = end
        return text

    def starts_with(self, block: bytes, alignment: int = 4) -> bool:
        """Skip `block` and return True if the data go on with it (at `alignment`)."""
        self.align(alignment)
        if self.data.startswith(block, self.pos):
            self.pos += len(block)
            return True
        return False

    def strings(self) -> tuple:
        """Read a sequence of strings, as a tuple."""
        count = self.u32()
        return tuple(self.string() for _ in range(count))

    def doubles(self, count: int = -1) -> np.ndarray:
        """Read a float64 sequence (`count` < 0) or array of `count`, as a read-only array.

        The array is a view of the bytes (not writable, possibly not aligned in memory).
        """
        if count < 0:
            count = self.u32()
        if count:
            self.align(8)
        end = self.pos + 8 * count
        if end > len(self.data):
            raise ValueError('a truncated array')
        out = np.frombuffer(self.data, '<f8', count, self.pos)
        self.pos = end
        return out

    def packed(self, fmt: struct.Struct) -> tuple:
        """Read float64 fields packed as `fmt` (8-aligned), as Python floats."""
        self.align(8)
        values = fmt.unpack_from(self.data, self.pos)
        self.pos += fmt.size
        return values

    def done(self) -> None:
        """Raise ValueError if more than the final padding is left unread."""
        # rclpy's own serialization (`serialize_message`) ends 8 bytes after the last field.
        if len(self.data) - self.pos > 8:
            raise ValueError('trailing bytes')
