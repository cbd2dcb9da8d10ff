"""Real-frame check (issue 3): the PCL five-people Kinect frame through steps 1-6.

Five adults walk away from the camera (backs turned), short sleeves. The boxes below were
labelled by hand by looking at the colour image (zoomed crops): where forearm / neck skin is,
and patches of wall, poster and floor (the beige floor is inside the Chai & Ngan range).
"""

from pathlib import Path

import numpy as np
import pytest

from woz_console.perception.foreground import extract_foreground
from woz_console.perception.init_tracker import InitialisationTracker
from woz_console.perception.initialisation import detect_initialisation
from woz_console.perception.segmentation import segment_body_parts
from woz_console.perception.segmentation_config import SegmentationConfig
from woz_console.perception.skin import detect_skin
from woz_console.perception.skin_regions import classify_skin_regions
from woz_console.perception.types import Foreground

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data" / "real" / "pcl_five_people"
CFG = SegmentationConfig()

# (x0, y0, x1, y1), hand-labelled on the 640x480 colour image.
SKIN_BOXES = {
    "left man, left forearm + hand": (125, 195, 158, 335),
    "left man, face/neck in profile": (85, 85, 120, 135),
    "woman, right forearm": (228, 190, 246, 270),
    "white shirt, neck": (330, 135, 360, 160),
    "grey shirt, neck": (400, 125, 435, 150),
    "right man, right forearm + hand": (465, 215, 505, 365),
    "right man, neck": (515, 100, 555, 130),
}
NOT_SKIN_BOXES = {
    "left wall posters": (0, 0, 20, 200),
    "corridor poster board": (250, 95, 300, 185),
    "right wall": (612, 40, 640, 260),
    "ceiling": (240, 0, 460, 60),
    "floor between the people": (245, 345, 300, 470),
    "floor, right": (580, 330, 640, 470),
}


@pytest.fixture(scope="module")
def frame():
    if not DATA.is_dir():
        pytest.skip(f"real frame not present at {DATA}")
    from kinect_io.tum import TumSource
    with TumSource(DATA, realtime=False) as src:
        return next(iter(src))


@pytest.fixture(scope="module")
def foreground(frame):
    return extract_foreground(frame, config=CFG)


def test_several_people_are_reported_rather_than_one_picked(foreground):
    assert not foreground.found
    assert foreground.n_people >= 3  # two of the five walk shoulder to shoulder
    assert "no single person facing the robot" in foreground.reason
    # every box is a person-sized region in the people's rows, none is the wall or ceiling
    for b in foreground.person_boxes:
        assert b.height > 250 and b.y1 > 440


def test_people_not_floor_or_walls_in_the_foreground(foreground):
    fg = foreground.mask
    for name, (x0, y0, x1, y1) in NOT_SKIN_BOXES.items():
        assert fg[y0:y1, x0:x1].mean() < 0.05, name
    for name, (x0, y0, x1, y1) in SKIN_BOXES.items():
        assert fg[y0:y1, x0:x1].mean() > 0.5, name


def test_skin_finds_the_forearms_and_necks_and_not_the_walls(frame, foreground):
    skin = detect_skin(frame, foreground, config=CFG)
    for name, (x0, y0, x1, y1) in SKIN_BOXES.items():
        assert skin[y0:y1, x0:x1].mean() > 0.25, name
    inside = sum(skin[y0:y1, x0:x1].sum() for (x0, y0, x1, y1) in SKIN_BOXES.values())
    assert inside > 0.3 * skin.sum()  # a third of all skin in these small boxes (~4 % of the image)
    for name, (x0, y0, x1, y1) in NOT_SKIN_BOXES.items():
        assert skin[y0:y1, x0:x1].mean() < 0.02, name


def test_raw_skin_map_would_take_the_floor(frame):
    # Why step 3 is restricted to the foreground: on its own the colour range takes the floor.
    everywhere = Foreground(np.ones(frame.depth_m.shape, bool), True)
    skin = detect_skin(frame, everywhere, config=CFG)
    x0, y0, x1, y1 = NOT_SKIN_BOXES["floor between the people"]
    assert skin[y0:y1, x0:x1].mean() > 0.3


def test_forearms_are_classified_as_lower_arms(frame, foreground):
    regions = classify_skin_regions(detect_skin(frame, foreground, config=CFG), frame.depth_m,
                                    frame.intrinsics, config=CFG)
    for name in ("left man, left forearm + hand", "right man, right forearm + hand", "woman, right forearm"):
        x0, y0, x1, y1 = SKIN_BOXES[name]
        best = max(regions.regions, key=lambda r: r.mask[y0:y1, x0:x1].sum())
        assert best.case == "lower_arm", (name, best.case)


def test_the_later_steps_do_not_crash_and_give_a_clear_state(frame, foreground):
    assert not detect_initialisation(frame, foreground, config=CFG)
    tr = InitialisationTracker(CFG)
    state, init = tr.update(tr.initial_state(), frame, foreground, frame.t_s)
    assert init is None and state.phase == "waiting" and "no single person" in state.reason
    parts = segment_body_parts(frame, initialisation=None, config=CFG)
    assert not parts.labels.any() and "no single person" in parts.notes[0]
