"""Kinect v1 11-bit packed depth: unpack (and pack, for fakes) — 8 pixels in every 11 bytes."""

from __future__ import annotations

import numpy as np

#: raw value the camera sends where it has no reading (libfreenect FREENECT_DEPTH_RAW_NO_VALUE).
NO_READING_RAW = 2047
BITS = 11


def unpack_11bit(data: bytes | memoryview | np.ndarray, width: int = 640, height: int = 480) -> np.ndarray:
    """MSB-first packed 11-bit stream -> (height, width) uint16 raw disparity (0..2047).

    Each group of 11 bytes holds 8 pixels, most significant bit first (OpenKinect protocol
    notes; libfreenect convert_packed11_to_16bit). Vectorised over groups: each output pixel is
    built from the 2-3 bytes that hold its bits.
    """
    n = width * height
    if n % 8:
        raise ValueError("pixel count must be a multiple of 8")
    raw = np.frombuffer(data, dtype=np.uint8) if not isinstance(data, np.ndarray) else data.reshape(-1)
    need = n * BITS // 8
    if raw.size != need:
        raise ValueError(f"11-bit depth frame must be {need} bytes, got {raw.size}")
    r = raw.reshape(-1, 11).astype(np.uint16).T  # r[k] = byte k of every group
    out = np.empty((8, n // 8), dtype=np.uint16)
    out[0] = (r[0] << 3) | (r[1] >> 5)
    out[1] = ((r[1] << 6) | (r[2] >> 2)) & 0x7FF
    out[2] = ((r[2] << 9) | (r[3] << 1) | (r[4] >> 7)) & 0x7FF
    out[3] = ((r[4] << 4) | (r[5] >> 4)) & 0x7FF
    out[4] = ((r[5] << 7) | (r[6] >> 1)) & 0x7FF
    out[5] = ((r[6] << 10) | (r[7] << 2) | (r[8] >> 6)) & 0x7FF
    out[6] = ((r[8] << 5) | (r[9] >> 3)) & 0x7FF
    out[7] = ((r[9] << 8) | r[10]) & 0x7FF
    return np.ascontiguousarray(out.T).reshape(height, width)


def pack_11bit(raw_u16: np.ndarray) -> bytes:
    """(H, W) raw values (< 2048) -> the camera's MSB-first 11-bit byte stream."""
    v = np.asarray(raw_u16)
    if v.size % 8:
        raise ValueError("pixel count must be a multiple of 8")
    if v.size and (v.min() < 0 or v.max() > 0x7FF):
        raise ValueError("raw depth values must be in 0..2047")
    # Big-endian 16-bit, keep the low 11 bits of each value (MSB first), then pack 8 bits a byte.
    bits = np.unpackbits(v.astype(">u2").reshape(-1, 1).view(np.uint8), axis=1)[:, 16 - BITS:]
    return np.packbits(bits.reshape(-1)).tobytes()
