"""Where the BlazePose landmark model lives and the checksums that pin it (no imports of the runtime)."""

from __future__ import annotations

import os
from pathlib import Path

# @mediapipe/pose on the npm registry (Apache-2.0, Google). Version and checksums pinned so an
# install is reproducible; scripts/fetch_blazepose.py verifies both.
NPM_PACKAGE = "@mediapipe/pose@0.5.1675469404"
NPM_INTEGRITY = ("sha512-DFZsNWTsSphRIZppnUCuunzBiHP2FdJXR9ehc7mMi4KG+oPaOH0Em3d6kr7Py+TSyTXC1doH88K"
                 "cF28k2sBxsQ==")
MODEL_FILE = "pose_landmark_full.tflite"
MODEL_SHA256 = "e9a5c5cb17f736fafd4c2ec1da3b3d331d6edbe8a0d32395855aeb2cdfd64b9f"


def model_dir() -> Path:
    """$WOZ_MODEL_DIR, else ~/.cache/woz-console/models (outside the repository)."""
    env = os.environ.get("WOZ_MODEL_DIR")
    return Path(env) if env else Path.home() / ".cache" / "woz-console" / "models"


def model_path() -> Path:
    return model_dir() / MODEL_FILE
