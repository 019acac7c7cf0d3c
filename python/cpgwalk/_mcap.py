"""``read_mcap``: an MCAP log (simulated or from the bench) back into numpy arrays."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterator
from typing import Any

import numpy as np
import numpy.typing as npt

from ._cpgwalk import GaitFileError, GaitIOError


def _flatten(prefix: str, value: Any) -> Iterator[tuple[str, float]]:
    """The numeric leaves of a decoded JSON message as ``("a.b", x)`` pairs (booleans as
    0/1, arrays indexed ``a.0``); strings and nulls are skipped."""
    if isinstance(value, bool):
        yield prefix, float(value)
    elif isinstance(value, (int, float)):
        yield prefix, float(value)
    elif isinstance(value, dict):
        for k, v in value.items():
            yield from _flatten(f"{prefix}.{k}" if prefix else str(k), v)
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _flatten(f"{prefix}.{i}" if prefix else str(i), v)


def read_mcap(path: str | os.PathLike[str]) -> dict[str, dict[str, npt.NDArray[np.float64]]]:
    """Reads an MCAP file with JSON-encoded messages into ``{topic: {column: array}}``.

    Every numeric field of the messages becomes a float64 column (nested fields joined with
    dots, booleans as 0/1); ``t`` is the message's ``log_time`` in seconds. A field missing
    from some messages of a topic is NaN there. Messages in other encodings are skipped.
    Needs the ``mcap`` package (``pip install cpgwalk[mcap]``).
    """
    try:
        from mcap.reader import make_reader
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("read_mcap needs the mcap package: pip install 'cpgwalk[mcap]'") from e

    rows: dict[str, list[dict[str, float]]] = {}
    try:
        stream = open(path, "rb")  # noqa: SIM115 - closed below
    except OSError as e:
        raise GaitIOError(e.errno or 0, e.strerror or str(e), os.fspath(path)) from e
    with stream:
        try:
            for _schema, channel, message in make_reader(stream).iter_messages(log_time_order=True):
                if channel.message_encoding != "json":
                    continue
                fields = dict(_flatten("", json.loads(message.data)))
                fields["t"] = message.log_time / 1e9
                rows.setdefault(channel.topic, []).append(fields)
        except (ValueError, KeyError, EOFError) as e:
            raise GaitFileError(f"{os.fspath(path)}: not a readable MCAP file: {e}") from e
        except Exception as e:  # the mcap reader's own errors
            if type(e).__module__.startswith("mcap"):
                raise GaitFileError(f"{os.fspath(path)}: not a readable MCAP file: {e}") from e
            raise
    out: dict[str, dict[str, npt.NDArray[np.float64]]] = {}
    for topic, messages in rows.items():
        names: dict[str, None] = {"t": None}
        for m in messages:
            names.update(dict.fromkeys(m))
        out[topic] = {
            name: np.array([m.get(name, math.nan) for m in messages], dtype=np.float64)
            for name in names
        }
    return out
