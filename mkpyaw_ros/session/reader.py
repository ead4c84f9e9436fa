"""Read a recorded mkpyaw session (.mcap, docs/recording.md) without ROS.

``read_session(path) -> Session``: configuration and profiles from the attachments, every channel
with its schema, every message (raw CDR bytes plus times), decoded on demand with mcap-ros2-support
from the schema embedded in the file (custom message types need no installed package).

Errors (``SessionError``, a ``ValueError`` so the CLI prints one line):
- not an MCAP file (bad magic), a corrupt record (CRC mismatch, undecodable chunk, garbage length);
- a foreign MCAP file: no ``mkpyaw_session`` metadata record, or no configuration attachment.
A truncated file (the recorder was killed; no footer) is read up to its last complete record, i.e. up
to the last chunk that was fully written, with a ``TruncatedSessionWarning``; ``Session.truncated``
is then True.  The file is always read as a stream (the summary section is not needed).
"""
from __future__ import annotations

import io
import os
import struct
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Optional

import yaml

from ..errors import MkpyawError

__all__ = ["SessionError", "TruncatedSessionWarning", "ChannelInfo", "RecordedMessage", "Session",
           "read_session", "read_mcap_bytes", "RecordStream", "SESSION_METADATA", "POSE_TYPE", "RESULT_TYPE",
           "POSE_ARRAY_TYPE", "VEHICLE_RESULT_TYPE"]

SESSION_METADATA = "mkpyaw_session"
POSE_TYPE = "geometry_msgs/msg/PoseStamped"
RESULT_TYPE = "mkpyaw_interfaces/msg/WheelsetContact"
#: the vehicle topics (docs/ros.md "Vehicle topics"): one pose per wheelset in, one result per step out
POSE_ARRAY_TYPE = "geometry_msgs/msg/PoseArray"
VEHICLE_RESULT_TYPE = "mkpyaw_interfaces/msg/VehicleContact"
SUPPORTED_FORMAT_VERSIONS = ("1",)


class SessionError(MkpyawError, ValueError):
    """The file cannot be used as an mkpyaw session (corrupt, foreign, incomplete)."""


class TruncatedSessionWarning(UserWarning):
    """The session file ends early; it was read up to its last complete record."""


@dataclass(frozen=True)
class ChannelInfo:
    """One recorded topic: its message type, the embedded schema text and the channel metadata."""

    id: int
    topic: str
    schema_name: str
    schema_encoding: str
    schema_data: bytes
    message_encoding: str
    metadata: dict[str, str]


@dataclass(frozen=True)
class RecordedMessage:
    """One message: topic, receipt time (log_time, ns), header stamp (publish_time, ns), raw CDR bytes."""

    topic: str
    log_time_ns: int
    publish_time_ns: int
    sequence: int
    data: bytes


@dataclass
class Session:
    """Everything a recording holds (see docs/recording.md)."""

    path: Path
    metadata: dict[str, str]
    config_yaml: str
    config: dict[str, Any]
    attachments: dict[str, bytes]
    channels: dict[str, ChannelInfo]
    messages: list[RecordedMessage]
    truncated: bool = False
    warnings: list[str] = field(default_factory=list)
    attachment_times_ns: dict[str, int] = field(default_factory=dict)
    _decoders: dict[str, Callable[[bytes], Any]] = field(default_factory=dict, repr=False)

    @property
    def profiles(self) -> dict[str, str]:
        """Profile attachments of the recording.

        Returns
        -------
        dict of str to str
            ``profiles/<side>_<wheel|rail>_<name>.csv`` -> its text (docs/recording.md).
        """
        return {k: v.decode("utf-8") for k, v in self.attachments.items() if k.startswith("profiles/")}

    def config_versions(self) -> list[tuple[int, str]]:
        """The configuration in force from each time on.

        Returns
        -------
        list of (int, str)
            (log_time_ns, YAML text): ``config.yaml`` at time 0, then every runtime change
            ``config_changes/<n>.yaml`` written by the recorder, in time order.
        """
        out = [(0, self.config_yaml)]
        changes = sorted((self.attachment_times_ns.get(k, 0), k) for k in self.attachments
                         if k.startswith("config_changes/"))
        out += [(t, _text(self.attachments[k], f"attachment {k!r}", self.path)) for t, k in changes]
        return out

    def topics(self, schema_name: str | None = None) -> list[str]:
        """Recorded topics, optionally only those of one message type.

        Parameters
        ----------
        schema_name : str, optional
            A message type such as ``POSE_TYPE`` or ``RESULT_TYPE``.

        Returns
        -------
        list of str
            Sorted topic names.
        """
        return sorted(t for t, c in self.channels.items() if schema_name is None or c.schema_name == schema_name)

    def decoder(self, topic: str) -> Callable[[bytes], Any]:
        """CDR decoder of a topic, built from the schema embedded in the file (mcap-ros2-support).

        Parameters
        ----------
        topic : str
            A recorded topic.

        Returns
        -------
        callable
            ``decoder(cdr_bytes) -> message`` (attribute access, field names of the .msg).

        Raises
        ------
        SessionError
            The embedded schema cannot be parsed or its encoding is not cdr/ros2msg.
        """
        dec = self._decoders.get(topic)
        if dec is None:
            from mcap.exceptions import McapError
            from mcap.records import Schema
            from mcap_ros2.decoder import DecoderFactory

            ch = self.channels[topic]
            schema = Schema(id=1, name=ch.schema_name, encoding=ch.schema_encoding, data=ch.schema_data)
            try:
                dec = DecoderFactory().decoder_for(ch.message_encoding, schema)
            except (McapError, ValueError, NotImplementedError) as exc:  # what mcap_ros2's schema parser raises
                raise SessionError(f"{self.path}: cannot build a decoder for {topic} ({ch.schema_name}): "
                                   f"{exc}") from exc
            if dec is None:
                raise SessionError(f"{self.path}: topic {topic}: unsupported encoding "
                                   f"{ch.message_encoding!r}/{ch.schema_encoding!r} (expected cdr/ros2msg)")
            self._decoders[topic] = dec
        return dec

    def decode(self, msg: RecordedMessage) -> Any:
        """Decode one recorded message.

        Parameters
        ----------
        msg : RecordedMessage
            A message of this session.

        Returns
        -------
        object
            The decoded ROS message (attribute access, field names of the .msg).

        Raises
        ------
        SessionError
            The bytes do not decode with the topic's schema.
        """
        dec = self.decoder(msg.topic)
        try:
            return dec(msg.data)
        except (ValueError, struct.error, IndexError, RuntimeError, NotImplementedError) as exc:  # mcap_ros2 CDR
            raise SessionError(f"{self.path}: undecodable message on {msg.topic} at log time "
                               f"{msg.log_time_ns} ns: {exc}") from exc

    def iter_messages(self, topics: Optional[list[str]] = None) -> Iterator[RecordedMessage]:
        """Messages in log-time order, optionally only some topics.

        Parameters
        ----------
        topics : list of str, optional
            Topics to keep (default: all).

        Yields
        ------
        RecordedMessage
            In log-time order.
        """
        wanted = None if topics is None else set(topics)
        for m in self.messages:
            if wanted is None or m.topic in wanted:
                yield m


def _text(b: bytes, what: str, path: Path) -> str:
    try:
        return b.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SessionError(f"{path}: {what} is not UTF-8 text") from exc


MCAP_MAGIC = b"\x89MCAP0\r\n"


def read_mcap_bytes(path: str | os.PathLike[str]) -> bytes:
    """The bytes of an MCAP file, checked for the magic.

    Parameters
    ----------
    path : str or os.PathLike
        The file.

    Returns
    -------
    bytes
        Its whole content.

    Raises
    ------
    FileNotFoundError
        No such file.
    SessionError
        The file does not start with the MCAP magic bytes.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"session file not found: {path}")
    raw = path.read_bytes()
    if len(raw) < 8 or raw[:8] != MCAP_MAGIC:
        raise SessionError(f"{path}: not an MCAP file (bad magic bytes)")
    return raw


def _corrupt_errors() -> tuple[type[BaseException], ...]:
    """What the mcap stream reader raises on damaged bytes (measured by cutting and flipping bytes of a
    recording): its own errors, CRC / UTF-8 errors (ValueError), struct and overflow errors of garbage
    lengths, and the decompressors' errors (zstd; lz4 raises RuntimeError)."""
    from mcap.exceptions import McapError

    errs: list[type[BaseException]] = [McapError, ValueError, struct.error, OverflowError, EOFError, RuntimeError]
    try:
        import zstandard

        errs.append(zstandard.ZstdError)
    except ImportError:  # pragma: no cover - zstandard is in requirements.lock
        pass
    return tuple(errs)


class RecordStream:
    """The records of an MCAP file's bytes in file order, read as a stream (no summary needed).

    The one reader of possibly truncated recordings (used by :func:`read_session` and
    :func:`mkpyaw_ros.session.recovery.recover`): a file that stops inside a record (a killed writer:
    no footer) ends the iteration with ``truncated`` set; damaged bytes before the end raise
    ``SessionError`` ("corrupt").  Iterate once.

    Parameters
    ----------
    raw : bytes
        The whole file (see :func:`read_mcap_bytes`).
    path : str or os.PathLike
        Its name, for the error messages.
    """

    def __init__(self, raw: bytes, path: str | os.PathLike[str]) -> None:
        self.raw = raw
        self.path = path
        self.truncated = False
        self.footer_seen = False
        self.messages = 0

    def __iter__(self) -> Iterator[Any]:
        from mcap import records as R
        from mcap.exceptions import EndOfFile, InvalidMagic
        from mcap.stream_reader import StreamReader

        corrupt = _corrupt_errors()
        it = StreamReader(io.BytesIO(self.raw), validate_crcs=True, record_size_limit=len(self.raw) + 64).records
        while True:
            try:
                rec = next(it)
            except StopIteration:
                return
            except (EndOfFile, InvalidMagic):
                # EndOfFile inside a record, or the end magic missing/cut: the file stops early.
                self.truncated = True
                return
            except corrupt as exc:
                if _is_eof_like(exc) or self.footer_seen:  # a record cut short, or only the closing magic damaged
                    self.truncated = True
                    return
                raise SessionError(f"{self.path}: corrupt MCAP file after {self.messages} messages: "
                                   f"{type(exc).__name__}: {exc}") from exc
            if isinstance(rec, R.Footer):
                self.footer_seen = True
            elif isinstance(rec, R.Message):
                self.messages += 1
            yield rec


def read_session(path: str | os.PathLike[str], *, require_config: bool = True) -> Session:
    """Read a session file (docs/recording.md), also a truncated one.

    Parameters
    ----------
    path : str or os.PathLike
        The .mcap file.
    require_config : bool
        Raise ``SessionError`` when the configuration attachment is missing (needed to recompute cases;
        ``mkpyaw play`` does not need it).

    Returns
    -------
    Session
        Everything the file holds; ``truncated`` (with a ``TruncatedSessionWarning``) when it ends early.

    Raises
    ------
    FileNotFoundError
        No such file.
    SessionError
        Not an MCAP file, a corrupt record, a foreign MCAP file, an unsupported format version, or no
        configuration (see the module docstring).
    """
    from mcap import records as R

    path = Path(path)
    raw = read_mcap_bytes(path)

    schemas: dict[int, Any] = {}
    channels: dict[str, ChannelInfo] = {}
    by_id: dict[int, ChannelInfo] = {}
    messages: list[RecordedMessage] = []
    attachments: dict[str, bytes] = {}
    att_times: dict[str, int] = {}
    metadata: dict[str, dict[str, str]] = {}
    profile = ""
    notes: list[str] = []
    stream = RecordStream(raw, path)
    for rec in stream:
        if isinstance(rec, R.Header):
            profile = rec.profile
        elif isinstance(rec, R.Schema):
            schemas[rec.id] = rec
        elif isinstance(rec, R.Channel):
            sch = schemas.get(rec.schema_id)
            info = ChannelInfo(id=rec.id, topic=rec.topic, schema_name=sch.name if sch else "",
                               schema_encoding=sch.encoding if sch else "", schema_data=sch.data if sch else b"",
                               message_encoding=rec.message_encoding, metadata=dict(rec.metadata))
            channels[rec.topic] = info
            by_id[rec.id] = info
        elif isinstance(rec, R.Message):
            ch = by_id.get(rec.channel_id)
            if ch is None:
                raise SessionError(f"{path}: corrupt MCAP file: message on unknown channel {rec.channel_id}")
            messages.append(RecordedMessage(ch.topic, rec.log_time, rec.publish_time, rec.sequence, bytes(rec.data)))
        elif isinstance(rec, R.Attachment):
            attachments[rec.name] = bytes(rec.data)
            att_times[rec.name] = int(rec.log_time)
        elif isinstance(rec, R.Metadata):
            metadata[rec.name] = dict(rec.metadata)
    truncated = stream.truncated
    if truncated:
        msg = (f"{path}: truncated session file (no footer); read up to the last complete record: "
               f"{len(messages)} messages")
        notes.append(msg)
        warnings.warn(msg, TruncatedSessionWarning, stacklevel=2)

    if SESSION_METADATA not in metadata:
        raise SessionError(f"{path}: not an mkpyaw session (MCAP without a {SESSION_METADATA!r} metadata "
                           f"record{'; profile ' + repr(profile) if profile else ''}"
                           f"{'; the file is truncated before it' if truncated else ''})")
    meta = metadata[SESSION_METADATA]
    version = meta.get("format_version", "")
    if version not in SUPPORTED_FORMAT_VERSIONS:
        raise SessionError(f"{path}: unsupported mkpyaw session format_version {version!r} "
                           f"(this reader knows {', '.join(SUPPORTED_FORMAT_VERSIONS)})")
    cfg_name = meta.get("config_yaml_attachment", "config.yaml")
    config_yaml = ""
    config: dict[str, Any] = {}
    if cfg_name in attachments:
        config_yaml = _text(attachments[cfg_name], f"attachment {cfg_name!r}", path)
        try:
            config = yaml.safe_load(config_yaml) or {}
        except yaml.YAMLError as exc:
            raise SessionError(f"{path}: configuration attachment {cfg_name!r} is not valid YAML: {exc}") from exc
        if not isinstance(config, dict):
            raise SessionError(f"{path}: configuration attachment {cfg_name!r} is not a YAML mapping")
    elif require_config:
        raise SessionError(f"{path}: the session has no configuration attachment {cfg_name!r}"
                           f"{' (the file is truncated)' if truncated else ''}; cannot recompute its cases")
    messages.sort(key=lambda m: (m.log_time_ns, m.topic))
    return Session(path=path, metadata=meta, config_yaml=config_yaml, config=config, attachments=attachments,
                   channels=channels, messages=messages, truncated=truncated, warnings=notes,
                   attachment_times_ns=att_times)


def _is_eof_like(exc: BaseException) -> bool:
    """struct/zstd errors raised when a record is cut short behave like an end of file."""
    text = str(exc).lower()
    return isinstance(exc, (EOFError, struct.error)) or "unpack requires a buffer" in text or "end of file" in text
