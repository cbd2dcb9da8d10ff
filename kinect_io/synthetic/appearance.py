"""Per-person appearance of the synthetic scene: skin tones, clothing, hair, and the Chai & Ngan skin test."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Chai, D. & Ngan, K. N. (1999), "Face segmentation using skin-color map in videophone
# applications", IEEE TCSVT 9(4): skin when Cb in [77, 127] and Cr in [133, 173]
# (ITU-R BT.601 full-range YCbCr, the same as OpenCV's COLOR_RGB2YCrCb).
CHAI_NGAN_CB = (77.0, 127.0)
CHAI_NGAN_CR = (133.0, 173.0)

# Skin tone anchors, light -> dark, as (Y, Cb, Cr). Luminance spans the Monk Skin Tone Scale
# (Monk 2019; its swatches run from Y ~ 235 to Y ~ 35); chroma is kept inside Chai & Ngan with
# a margin so that Lambertian shading (which scales Cb-128 and Cr-128 with the light) keeps
# lit and half-shadowed skin inside the map, as real skin mostly is.
SKIN_TONES_YCBCR: tuple[tuple[float, float, float], ...] = (
    (205.0, 113.0, 145.0),
    (180.0, 111.0, 149.0),
    (155.0, 109.0, 152.0),
    (128.0, 110.0, 154.0),
    (100.0, 112.0, 154.0),
    (76.0, 114.0, 153.0),
)
N_SKIN_TONES = len(SKIN_TONES_YCBCR)

# Clothing (RGB 0-255). "far": clearly outside the skin map; "near": beige/khaki/salmon/brown
# shades just outside it (or at its edge), which real clothes often are.
SHIRT_FAR = ((40, 70, 150), (30, 40, 80), (60, 120, 60), (200, 200, 205), (235, 235, 235),
             (90, 90, 95), (25, 25, 30), (180, 30, 40), (100, 50, 130), (40, 120, 160),
             (150, 180, 210), (70, 95, 60))
SHIRT_NEAR = ((200, 185, 160), (215, 170, 150), (160, 140, 110))
TROUSERS_FAR = ((50, 65, 100), (35, 45, 75), (30, 30, 35), (85, 85, 90), (60, 80, 110))
TROUSERS_NEAR = ((170, 155, 120), (110, 95, 80))
HAIR = ((25, 20, 18), (30, 25, 22), (55, 40, 30), (85, 60, 40), (130, 125, 120), (190, 160, 110))
HAIR_P = (0.30, 0.22, 0.25, 0.12, 0.06, 0.05)
SHOES = ((30, 28, 28), (60, 45, 35), (200, 200, 200))


def ycbcr_to_rgb(y: float, cb: float, cr: float) -> np.ndarray:
    """BT.601 full-range YCbCr -> RGB (float, 0-255)."""
    r = y + 1.402 * (cr - 128.0)
    g = y - 0.344136 * (cb - 128.0) - 0.714136 * (cr - 128.0)
    b = y + 1.772 * (cb - 128.0)
    return np.array([r, g, b])


def rgb_to_cbcr(rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(..., 3) RGB -> (Cb, Cr) arrays, BT.601 full range."""
    rgb = np.asarray(rgb, dtype=np.float64)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    cb = 128.0 - 0.168736 * r - 0.331264 * g + 0.5 * b
    cr = 128.0 + 0.5 * r - 0.418688 * g - 0.081312 * b
    return cb, cr


def in_chai_ngan(rgb: np.ndarray) -> np.ndarray:
    """(..., 3) RGB -> bool mask of colours inside the Chai & Ngan skin map."""
    cb, cr = rgb_to_cbcr(rgb)
    return ((cb >= CHAI_NGAN_CB[0]) & (cb <= CHAI_NGAN_CB[1])
            & (cr >= CHAI_NGAN_CR[0]) & (cr <= CHAI_NGAN_CR[1]))


@dataclass(frozen=True, eq=False)
class Appearance:
    """Albedos (RGB 0-1) and clothing cut of one person."""

    skin_tone_index: int
    skin_rgb: np.ndarray
    hair_rgb: np.ndarray
    shirt_rgb: np.ndarray
    trousers_rgb: np.ndarray
    shoes_rgb: np.ndarray
    #: sleeve end, as a fraction of the upper-arm length from the shoulder (1 = at the elbow)
    sleeve_fraction: float
    #: shirt hem height as a fraction of stature (covers the lower trunk down to here)
    hem_height_ratio: float
    #: hair volume: 0 = very short, 1 = full
    hair_volume: float
    near_skin_clothes: bool


def sample_appearance(rng: np.random.Generator, skin_tone_index: int | None = None) -> Appearance:
    """Draw one person's appearance (skin tone index chosen at random unless given)."""
    if skin_tone_index is None:
        skin_tone_index = int(rng.integers(N_SKIN_TONES))
    y, cb, cr = SKIN_TONES_YCBCR[skin_tone_index]
    # Small per-person jitter of the tone, still well inside the map.
    y *= rng.uniform(0.95, 1.05)
    cb += rng.uniform(-3, 3)
    cr += rng.uniform(-3, 3)
    skin = np.clip(ycbcr_to_rgb(y, cb, cr), 0, 255) / 255.0
    near = bool(rng.random() < 0.2)
    shirt = SHIRT_NEAR[rng.integers(len(SHIRT_NEAR))] if near else SHIRT_FAR[rng.integers(len(SHIRT_FAR))]
    near_t = bool(rng.random() < 0.2)
    trousers = (TROUSERS_NEAR[rng.integers(len(TROUSERS_NEAR))] if near_t
                else TROUSERS_FAR[rng.integers(len(TROUSERS_FAR))])
    hair = HAIR[rng.choice(len(HAIR), p=HAIR_P)]
    shoes = SHOES[rng.integers(len(SHOES))]
    jitter = lambda c: np.clip(np.asarray(c, float) * rng.uniform(0.9, 1.1, 3), 0, 255) / 255.0  # noqa: E731
    return Appearance(
        skin_tone_index=skin_tone_index, skin_rgb=skin, hair_rgb=jitter(hair),
        shirt_rgb=jitter(shirt), trousers_rgb=jitter(trousers), shoes_rgb=jitter(shoes),
        sleeve_fraction=float(rng.uniform(0.72, 1.12)),
        hem_height_ratio=float(rng.uniform(0.50, 0.56)),
        hair_volume=float(rng.uniform(0.2, 1.0)), near_skin_clothes=near or near_t)
