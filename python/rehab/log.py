"""Read the run logs written by ``rehab_hal::log`` (MCAP, JSON messages).

Layout of a log: one channel per record type (``/telemetry``,
``/joint_state``, ``/events``, ...), JSON messages with JSON Schemas, and
MCAP metadata records ``software`` (versions), ``parameters`` (the run's
parameters) and ``log_summary`` (per topic ``<topic>.written`` and
``<topic>.dropped``, written by ``finish()``). Times are nanoseconds of the
controller clock.

:func:`read_log` returns, per topic, a dict of NumPy arrays, one per field,
in file order (which is the order the controller logged them):

- numbers become ``float64`` (JSON reals) or ``int64`` (JSON integers)
  arrays of shape ``(N,)``; booleans ``bool``; strings (enums) unicode;
- fixed-size arrays (``"x_star": [..4 values..]``) become 2-D arrays of
  shape ``(N, 4)``; nested arrays keep their extra dimensions;
- nested objects are flattened with dots: ``{"foot": {"x": 1}}`` gives the
  column ``"foot.x"``;
- every topic also has ``"log_time_ns"`` (``int64``), the MCAP log time.

A crashed run's file has no index or footer; by default the readers return
everything up to the last complete record (``strict=False``).

Requires the ``mcap`` package (and ``zstandard`` / ``lz4``, its
dependencies, for compressed chunks) and NumPy; no pandas.
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, Iterator, List, Tuple, Union

import numpy as np
from mcap.records import Channel, DataEnd, Message, Metadata
from mcap.stream_reader import StreamReader

__all__ = ["read_log", "read_metadata", "read_events", "LOG_TIME"]

#: Name of the column holding the MCAP log time (ns) of every message.
LOG_TIME = "log_time_ns"

PathLike = Union[str, "os.PathLike[str]"]


def _records(path: PathLike, strict: bool) -> Iterator[Any]:
    """Data-section records (chunks opened) in file order.

    With ``strict=False`` a truncated or damaged tail ends the iteration
    instead of raising: a killed run is readable up to its last chunk.
    """
    with open(os.fspath(path), "rb") as f:
        records = StreamReader(f).records
        while True:
            try:
                record = next(records)
            except StopIteration:
                return
            except Exception:
                if strict:
                    raise
                return
            if isinstance(record, DataEnd):
                return
            yield record


def _messages(path: PathLike, strict: bool) -> Iterator[Tuple[str, Message]]:
    channels: Dict[int, Channel] = {}
    for record in _records(path, strict):
        if isinstance(record, Channel):
            channels[record.id] = record
        elif isinstance(record, Message):
            channel = channels.get(record.channel_id)
            if channel is None:
                raise ValueError(f"message on unknown channel {record.channel_id}")
            if channel.message_encoding != "json":
                continue
            yield channel.topic, record


def _flatten(value: Dict[str, Any], prefix: str, out: Dict[str, Any]) -> None:
    for key, item in value.items():
        name = f"{prefix}{key}"
        if isinstance(item, dict):
            _flatten(item, name + ".", out)
        else:
            out[name] = item


def _column(name: str, values: List[Any]) -> np.ndarray:
    if all(isinstance(v, bool) for v in values):
        return np.asarray(values, dtype=bool)
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return np.asarray(values, dtype=np.int64)
    if all(isinstance(v, str) for v in values):
        return np.asarray(values, dtype=str)
    try:
        return np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise ValueError(f"field {name!r} has no common numeric shape") from err


def read_log(path: PathLike, strict: bool = False) -> Dict[str, Dict[str, np.ndarray]]:
    """Every JSON channel of the log at ``path`` as ``{topic: {field: array}}``.

    See the module documentation for the column layout. All messages of a
    topic must have the same fields (they do: one record type per topic).
    ``strict=True`` raises on a truncated file instead of returning the
    readable prefix.
    """
    rows: Dict[str, List[Dict[str, Any]]] = {}
    times: Dict[str, List[int]] = {}
    for topic, message in _messages(path, strict):
        flat: Dict[str, Any] = {}
        _flatten(json.loads(message.data), "", flat)
        rows.setdefault(topic, []).append(flat)
        times.setdefault(topic, []).append(message.log_time)

    out: Dict[str, Dict[str, np.ndarray]] = {}
    for topic, messages in rows.items():
        fields = list(messages[0].keys())
        for i, m in enumerate(messages):
            if list(m.keys()) != fields:
                raise ValueError(f"{topic}: message {i} has fields {list(m)} not {fields}")
        columns = {name: _column(name, [m[name] for m in messages]) for name in fields}
        columns[LOG_TIME] = np.asarray(times[topic], dtype=np.int64)
        out[topic] = columns
    return out


def read_metadata(path: PathLike, strict: bool = False) -> Dict[str, Dict[str, str]]:
    """The metadata records of the log as ``{name: {key: value}}``.

    Names written by the logger: ``software``, ``parameters`` and, once the
    run finished, ``log_summary``. A name written twice keeps its last
    record.
    """
    out: Dict[str, Dict[str, str]] = {}
    for record in _records(path, strict):
        if isinstance(record, Metadata):
            out[record.name] = dict(record.metadata)
    return out


def read_events(
    path: PathLike, topic: str = "/events", strict: bool = False
) -> List[Dict[str, Any]]:
    """The events of the log, in order, as dicts (``time_ns``, ``kind``,
    ``message`` and ``log_time_ns``)."""
    events = []
    for t, message in _messages(path, strict):
        if t == topic:
            event = json.loads(message.data)
            event[LOG_TIME] = message.log_time
            events.append(event)
    return events
