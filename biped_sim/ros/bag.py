"""rosbag2 bags with MCAP storage, written and read through the `rosbags` library (no rclpy).

`BagWriter` takes CDR-serialized messages (what an rclpy raw subscription receives, or
`rclpy.serialization.serialize_message` returns) and writes a rosbag2 directory: metadata.yaml
plus one .mcap file, with each topic's type, message definition and offered QoS profiles.
`read_bag` returns every message of a bag deserialized with the Jazzy type store, so that bags
recorded elsewhere (``ros2 bag record``) read the same way.
"""

from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Iterable, List, Optional, Tuple

from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                QosTime)
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.serde import SerdeError
from rosbags.typesys import get_typestore, Stores

METADATA_VERSION = 8      # readable by rosbag2 on Jazzy
_TYPESTORE = None


def typestore():
    """Return the (cached) rosbags type store of ROS 2 Jazzy's standard messages."""
    global _TYPESTORE
    if _TYPESTORE is None:
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


@dataclass(frozen=True)
class TopicQos:
    """The QoS a topic was offered with: reliable or not, transient local or not, depth."""

    reliable: bool = True
    transient_local: bool = False
    depth: int = 10

    def to_rosbags(self) -> Qos:
        """Return the profile in rosbags' form (recorded in metadata.yaml)."""
        zero = QosTime(0, 0)
        return Qos(QosHistory.KEEP_LAST, self.depth,
                   QosReliability.RELIABLE if self.reliable else QosReliability.BEST_EFFORT,
                   QosDurability.TRANSIENT_LOCAL if self.transient_local
                   else QosDurability.VOLATILE, zero, zero, QosLiveliness.AUTOMATIC, zero, False)


class BagWriter:
    """Writes one bag; use as a context manager so that it is always closed (metadata written)."""

    def __init__(self, path: Path, custom_data: Optional[Dict[str, str]] = None):
        """Create the bag directory `path` (it must not exist yet)."""
        self.path = Path(path)
        if self.path.exists():
            raise FileExistsError(f'bag {self.path} exists already; choose another path')
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._writer = Writer(self.path, version=METADATA_VERSION,
                              storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        for key, value in (custom_data or {}).items():
            self._writer.set_custom_data(key, str(value))
        self._connections = {}
        self.counts: Dict[str, int] = {}
        self.closed = False

    def add_topic(self, name: str, msgtype: str, qos: TopicQos = TopicQos()) -> None:
        """Declare a topic, e.g. ('/zmp', 'geometry_msgs/msg/PointStamped')."""
        if name not in self._connections:
            self._connections[name] = self._writer.add_connection(
                name, msgtype, typestore=typestore(), offered_qos_profiles=[qos.to_rosbags()])
            self.counts[name] = 0

    def write(self, name: str, t_ns: int, data: bytes) -> None:
        """Write one serialized message received at `t_ns` [ns] on a declared topic."""
        self._writer.write(self._connections[name], int(t_ns), bytes(data))
        self.counts[name] += 1

    def flush(self) -> None:
        """Write the messages buffered so far to the file, as a complete MCAP chunk.

        rosbags keeps up to 1 MiB of messages in memory before it writes a chunk; a process
        killed before `close` loses them. After a flush they are on disk, and
        `biped_sim.ros.bag_repair` recovers them from a bag that was never closed.
        """
        storage = getattr(self._writer, 'storage', None)
        chunk = getattr(storage, 'chunk', None)
        if self.closed or chunk is None or not hasattr(storage, 'close_chunk'):
            return
        if chunk.bio.tell():
            storage.close_chunk()
        storage.bio.flush()

    def close(self) -> None:
        """Flush and close the bag (idempotent)."""
        if not self.closed:
            self.closed = True
            self._writer.close()

    def __enter__(self) -> 'BagWriter':
        """Return the open writer."""
        return self

    def __exit__(self, *exc) -> None:
        """Close the bag, also after an error, so that what was written stays readable."""
        self.close()


def read_bag(path: Path, topics: Optional[Iterable[str]] = None
             ) -> Tuple[Dict[str, List[Tuple[int, object]]], Dict[str, str]]:
    """Return ({topic: [(t_ns, message), ...]}, custom data) of a rosbag2 bag directory."""
    wanted = None if topics is None else set(topics)
    out: Dict[str, List[Tuple[int, object]]] = {}
    with Reader(Path(path)) as reader:
        conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
        for conn, t_ns, raw in reader.messages(connections=conns):
            out.setdefault(conn.topic, []).append((t_ns, deserialize(raw, conn.msgtype)))
    return out, custom_data(path)


def deserialize(raw: bytes, msgtype: str):
    """Return a CDR message as a rosbags object, tolerating trailing bytes after the message.

    rmw_fastrtps (and so rclpy's serialize_message and raw subscriptions) can hand out a few
    bytes more than the message; rosbags' strict check refuses those, so parse without it.
    """
    store = typestore()
    try:
        return store.deserialize_cdr(raw, msgtype)
    except SerdeError as err:
        if 'size mismatch' not in str(err):
            raise
    msgdef = store.get_msgdef(msgtype)
    parse = msgdef.deserialize_cdr_le if raw[1] else msgdef.deserialize_cdr_be
    return parse(raw[4:], 0, msgdef.cls, store)[0]


def custom_data(path: Path) -> Dict[str, str]:
    """Return the custom_data of a bag's metadata.yaml ({} if it has none)."""
    import yaml
    meta = yaml.safe_load((Path(path) / 'metadata.yaml').read_text(encoding='utf-8'))
    return dict(meta.get('rosbag2_bagfile_information', {}).get('custom_data') or {})
