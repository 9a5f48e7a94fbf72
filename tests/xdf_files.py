"""A minimal XDF 1.0 writer for tests (spec: github.com/sccn/xdf/wiki/Specifications)."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np


def _chunk(tag: int, content: bytes) -> bytes:
    body = struct.pack("<H", tag) + content
    return struct.pack("<B", 4) + struct.pack("<I", len(body)) + body


def numeric_stream(name: str, kind: str, times, values: np.ndarray, srate: float,
                   channel_xml: str = "") -> dict:
    """A double64 stream: ``values`` shape (n_samples, n_channels)."""
    values = np.asarray(values, dtype="<f8")
    return {"header": (f"<?xml version='1.0'?><info><name>{name}</name><type>{kind}</type>"
                       f"<channel_count>{values.shape[1]}</channel_count>"
                       f"<nominal_srate>{srate}</nominal_srate>"
                       f"<channel_format>double64</channel_format><created_at>0</created_at>"
                       f"{channel_xml}</info>"),
            "samples": [struct.pack("<d", t) + row.tobytes() for t, row in zip(
                times, values, strict=True)]}


def marker_stream(times, labels) -> dict:
    """A string stream of type Markers named ``events``."""
    samples = []
    for t, label in zip(times, labels, strict=True):
        enc = label.encode()
        samples.append(struct.pack("<d", t) + b"\x01" + struct.pack("<B", len(enc)) + enc)
    return {"header": ("<?xml version='1.0'?><info><name>events</name><type>Markers</type>"
                       "<channel_count>1</channel_count><nominal_srate>0</nominal_srate>"
                       "<channel_format>string</channel_format><created_at>0</created_at>"
                       "</info>"),
            "samples": samples}


def write_xdf(path: Path, streams: list[dict]) -> None:
    """Write ``streams`` (from :func:`numeric_stream` / :func:`marker_stream`), every
    sample with its own time stamp."""
    out = b"XDF:" + _chunk(1, b"<?xml version='1.0'?><info><version>1.0</version></info>")
    for i, s in enumerate(streams, start=1):
        out += _chunk(2, struct.pack("<I", i) + s["header"].encode())
    for i, s in enumerate(streams, start=1):
        body = b"".join(b"\x08" + sample for sample in s["samples"])
        out += _chunk(3, struct.pack("<I", i) + b"\x04" + struct.pack("<I", len(s["samples"]))
                      + body)
    Path(path).write_bytes(out)
