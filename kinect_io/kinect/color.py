"""Kinect v1 Bayer colour: demosaic the camera's GRBG mosaic to RGB (pure, bytes in)."""

from __future__ import annotations

import cv2
import numpy as np

# The Kinect's 640x480 mosaic starts  G R G R ... / B G B G ...  (libfreenect
# convert_bayer_to_rgb, "Pixel arrangement"), i.e. GRBG. OpenCV names a Bayer code by the
# second row's second and third pixels (G, B) — so GRBG is COLOR_BayerGB2*, and the RGB variant
# gives channel order R, G, B. tests/kinect/test_kinect_color.py checks this on a constructed
# mosaic, because the naming is easy to get backwards.
BAYER_GRBG_TO_RGB = cv2.COLOR_BayerGB2RGB


def bayer_to_rgb(data: bytes | memoryview | np.ndarray, width: int = 640, height: int = 480) -> np.ndarray:
    """GRBG mosaic bytes -> (height, width, 3) uint8 RGB (bilinear demosaic)."""
    mosaic = np.frombuffer(data, dtype=np.uint8) if not isinstance(data, np.ndarray) else data
    if mosaic.size != width * height:
        raise ValueError(f"Bayer frame must be {width * height} bytes, got {mosaic.size}")
    return cv2.cvtColor(mosaic.reshape(height, width), BAYER_GRBG_TO_RGB)


def rgb_to_grbg_mosaic(rgb: np.ndarray) -> np.ndarray:
    """(H, W, 3) RGB -> (H, W) GRBG mosaic as the camera would sample it (for fakes and tests)."""
    rgb = np.asarray(rgb, dtype=np.uint8)
    m = np.empty(rgb.shape[:2], dtype=np.uint8)
    m[0::2, 0::2] = rgb[0::2, 0::2, 1]  # G
    m[0::2, 1::2] = rgb[0::2, 1::2, 0]  # R
    m[1::2, 0::2] = rgb[1::2, 0::2, 2]  # B
    m[1::2, 1::2] = rgb[1::2, 1::2, 1]  # G
    return m
