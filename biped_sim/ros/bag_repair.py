"""Recovering a bag whose writer was killed: what its MCAP file holds, as a new, closed bag.

A killed recorder leaves no metadata.yaml and an MCAP file without its summary and footer, so
neither rosbags nor the mcap reader opens it. The records it did write are complete up to the
last flushed chunk (`BagWriter.flush`): this module reads the file record by record from the
start (MCAP's layout: https://mcap.dev/spec), keeps every schema, channel and message up to
the first incomplete record, and writes them to a new bag with `BagWriter`.
"""

from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path
import struct
from typing import Dict, List, Optional, Tuple

from biped_sim.ros.bag import BagWriter, TopicQos

MAGIC = b'\x89MCAP0\r\n'
OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK, OP_DATA_END = 0x03, 0x04, 0x05, 0x06, 0x0F


class BagRepairError(RuntimeError):
    """The directory holds no MCAP file this module can read."""


@dataclass
class Recovered:
    """What a (possibly truncated) MCAP file holds."""

    schemas: Dict[int, str] = field(default_factory=dict)             # id -> message type
    channels: Dict[int, Tuple[str, str, TopicQos]] = field(default_factory=dict)
    messages: List[Tuple[int, int, bytes]] = field(default_factory=list)  # channel, t_ns, data
    truncated: bool = False          # the file ended inside a record (or before its end marker)


def _string(bio: BytesIO) -> str:
    (n,) = struct.unpack('<I', bio.read(4))
    return bio.read(n).decode()


def _qos(metadata: bytes) -> TopicQos:
    """Return the first offered QoS profile of a channel's metadata (defaults if none)."""
    from rosbags.interfaces import QosDurability, QosReliability
    from rosbags.rosbag2.storage_mcap import get_qos
    profiles = get_qos(metadata)
    if not profiles:
        return TopicQos()
    q = profiles[0]
    return TopicQos(q.reliability == QosReliability.RELIABLE,
                    q.durability == QosDurability.TRANSIENT_LOCAL, int(q.depth) or 10)


CUT, EXHAUSTED, ENDED = 'cut', 'exhausted', 'ended'


def _records(data: bytes, out: Recovered) -> str:
    """Parse the records of `data` into `out`.

    Returns:
        CUT at an incomplete record, ENDED at MCAP's data-end record, else EXHAUSTED.
    """
    at = 0
    while at < len(data):
        if at + 9 > len(data):
            return CUT
        op, length = data[at], struct.unpack_from('<Q', data, at + 1)[0]
        body = data[at + 9:at + 9 + length]
        if len(body) < length:
            return CUT
        at += 9 + length
        if op == OP_SCHEMA:
            bio = BytesIO(body)
            (sid,) = struct.unpack('<H', bio.read(2))
            out.schemas[sid] = _string(bio)
        elif op == OP_CHANNEL:
            bio = BytesIO(body)
            cid, sid = struct.unpack('<HH', bio.read(4))
            topic = _string(bio)
            _string(bio)                            # message encoding: cdr
            (n,) = struct.unpack('<I', bio.read(4))
            out.channels[cid] = (topic, out.schemas.get(sid, ''), _qos(bio.read(n)))
        elif op == OP_MESSAGE:
            cid, _seq, t_ns, _pub = struct.unpack_from('<HIQQ', body)
            out.messages.append((cid, t_ns, bytes(body[22:])))
        elif op == OP_CHUNK:
            _start, _end, size, _crc = struct.unpack_from('<QQQI', body)
            bio = BytesIO(body[28:])
            compression = _string(bio)
            (n,) = struct.unpack('<Q', bio.read(8))
            inner = bio.read(n)
            if compression:
                from rosbags.rosbag2.storage_mcap import DECOMPRESSORS
                if compression not in DECOMPRESSORS:
                    raise BagRepairError(f'chunk compression {compression!r} is not supported')
                inner = DECOMPRESSORS[compression](inner, size)
            if _records(inner, out) == CUT:
                return CUT
        elif op == OP_DATA_END:
            return ENDED
    return EXHAUSTED


def read_mcap(path: Path) -> Recovered:
    """Return every complete record of the MCAP file `path`, however it ends."""
    data = Path(path).read_bytes()
    if not data.startswith(MAGIC):
        raise BagRepairError(f'{path} is not an MCAP file (no magic bytes)')
    out = Recovered()
    # Without the data-end record the writer did not finish, even if no record is cut.
    out.truncated = _records(data[len(MAGIC):], out) != ENDED
    return out


def mcap_file(bag: Path) -> Path:
    """Return the bag directory's single .mcap file."""
    files = sorted(Path(bag).glob('*.mcap'))
    if len(files) != 1:
        raise BagRepairError(f'{bag}: expected one .mcap file, found {len(files)}')
    return files[0]


def repair(bag: Path, out: Optional[Path] = None) -> Tuple[Path, Recovered]:
    """Write what `bag` holds to a new bag `out` (default: `<bag>_repaired`); return both.

    Messages keep their topics, types, offered QoS and receive times; messages of a channel
    whose type is unknown (its schema was lost) are dropped and counted by the caller from
    `Recovered.messages`.
    """
    bag = Path(bag)
    found = read_mcap(mcap_file(bag))
    out = Path(out) if out is not None else bag.with_name(bag.name + '_repaired')
    with BagWriter(out, {'repaired_from': str(bag)}) as writer:
        for topic, msgtype, qos in found.channels.values():
            if msgtype:
                writer.add_topic(topic, msgtype, qos)
        for cid, t_ns, data in found.messages:
            topic, msgtype, _ = found.channels.get(cid, ('', '', None))
            if msgtype:
                writer.write(topic, t_ns, data)
    return out, found
