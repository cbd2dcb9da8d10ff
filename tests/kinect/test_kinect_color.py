"""Bayer GRBG decoding on constructed mosaics — and that OpenCV's name for it is BayerGB."""

import cv2
import numpy as np

from kinect_io.kinect.color import BAYER_GRBG_TO_RGB, bayer_to_rgb, rgb_to_grbg_mosaic


def test_mosaic_layout_is_grbg():
    rgb = np.zeros((2, 2, 3), np.uint8)
    rgb[..., 0], rgb[..., 1], rgb[..., 2] = 10, 20, 30
    # row 0: G R, row 1: B G (libfreenect's documented pixel arrangement)
    assert rgb_to_grbg_mosaic(rgb).tolist() == [[20, 10], [30, 20]]


def test_flat_colours_decode_exactly():
    for colour in [(200, 100, 30), (10, 240, 60), (0, 0, 255)]:
        rgb = np.empty((480, 640, 3), np.uint8)
        rgb[:] = colour
        out = bayer_to_rgb(rgb_to_grbg_mosaic(rgb).tobytes())
        assert out.shape == (480, 640, 3) and out.dtype == np.uint8
        assert (np.abs(out[2:-2, 2:-2].astype(int) - colour) <= 1).all(), colour


def test_other_pattern_names_would_be_wrong():
    rgb = np.empty((64, 64, 3), np.uint8)
    rgb[:] = (220, 120, 20)
    mosaic = rgb_to_grbg_mosaic(rgb)
    assert BAYER_GRBG_TO_RGB == cv2.COLOR_BayerGB2RGB
    for wrong in (cv2.COLOR_BayerRG2RGB, cv2.COLOR_BayerBG2RGB, cv2.COLOR_BayerGR2RGB):
        px = cv2.cvtColor(mosaic, wrong)[32, 32]
        assert np.abs(px.astype(int) - (220, 120, 20)).max() > 50


def test_smooth_image_round_trip_is_close():
    yy, xx = np.mgrid[0:480, 0:640]
    rgb = np.stack([xx * 255 // 639, yy * 255 // 479, (xx + yy) * 255 // 1118], -1).astype(np.uint8)
    out = bayer_to_rgb(rgb_to_grbg_mosaic(rgb))
    assert np.abs(out[4:-4, 4:-4].astype(int) - rgb[4:-4, 4:-4]).mean() < 2.0
