"""Console pieces without a browser: feed drawing, frame stamp, roles, stage views, panel HTML."""

from __future__ import annotations

import cv2
import numpy as np

from kinect_io.body import PART_COLORS_RGB
from woz_console.gui.accessibility_panel import level_html, strip_html
from woz_console.gui.feeds import colorize_depth, draw_part_boxes, read_stamp, stamp_index
from woz_console.gui.observer import Roles
from woz_console.gui.status_panel import now_html
from woz_console.gui.view import ConsoleView, RunnerView, StaticPoseEntry, stage_views
from woz_console.perception.types import Box


def test_boxes_drawn_in_paper_colours():
    rgb = np.full((480, 640, 3), 128, np.uint8)
    out = draw_part_boxes(rgb, {"head": Box(100, 100, 160, 170), "left_lower_arm": Box(300, 200, 340, 300),
                                "upper_trunk": None})
    assert tuple(out[140, 100]) == PART_COLORS_RGB["head"]  # left edge of the head box
    assert tuple(out[250, 339]) == PART_COLORS_RGB["left_lower_arm"]  # right edge, half-open box
    assert tuple(rgb[140, 100]) == (128, 128, 128), "the input frame must not be drawn on"
    assert tuple(out[400, 500]) == (128, 128, 128)


def test_depth_colour_map():
    depth = np.zeros((480, 640), np.float32)
    depth[:, 320:] = 0.6
    depth[:, 600:] = 3.9
    out = colorize_depth(depth)
    assert tuple(out[10, 10]) == (0, 0, 0)  # no reading
    near, far = out[10, 400].astype(int), out[10, 620].astype(int)
    assert near[0] > near[2] and far[2] > far[0]  # near is red, far is blue (TURBO)


def test_depth_colour_map_matches_the_plain_turbo_lookup_pixel_for_pixel():
    # The fast masked path must draw exactly what the plain one did: TURBO of the clipped scale,
    # black where there is no reading (0 or negative), NaN left to the colour map as before.
    rng = np.random.default_rng(3)
    depth = rng.uniform(0.2, 5.0, (480, 640)).astype(np.float32)
    depth[rng.random((480, 640)) < 0.4] = 0.0
    depth[:3, :3] = -1.0
    fg = np.zeros((480, 640), bool)
    fg[100:200, 300:400] = True
    u8 = (np.clip((4.0 - depth) / 3.5, 0.0, 1.0) * 255.0).astype(np.uint8)
    expected = cv2.cvtColor(cv2.applyColorMap(u8, cv2.COLORMAP_TURBO), cv2.COLOR_BGR2RGB)
    expected[depth <= 0] = 0
    assert np.array_equal(colorize_depth(depth), expected)
    outlined = colorize_depth(depth, foreground=fg)
    assert tuple(outlined[100, 350]) == (255, 255, 255) and np.array_equal(outlined[300:], expected[300:])
    # The feed encodes the BGR twin directly: the same picture, the same JPEG bytes.
    from woz_console.gui.feeds import colorize_depth_bgr, encode_jpeg, encode_jpeg_bgr
    bgr = colorize_depth_bgr(depth, foreground=fg)
    assert np.array_equal(bgr[..., ::-1], outlined)
    assert encode_jpeg_bgr(bgr, 75) == encode_jpeg(outlined, 75)


def test_stamp_survives_jpeg():
    rgb = (np.random.default_rng(1).random((480, 640, 3)) * 255).astype(np.uint8)
    for index in (0, 1, 777, 2 ** 20 - 1):
        stamped = stamp_index(rgb, index)
        ok, buf = cv2.imencode(".jpg", stamped, [cv2.IMWRITE_JPEG_QUALITY, 75])
        decoded = cv2.imdecode(buf, cv2.IMREAD_COLOR)
        assert read_stamp(decoded) == index
    assert read_stamp(np.zeros((480, 640, 3), np.uint8)) is None


def test_roles_first_is_operator_and_observer_link_never():
    roles = Roles()
    assert roles.assign(1, wants_observer=True) == "observer"  # observer link, even with no operator
    assert roles.assign(2, wants_observer=False) == "operator"
    assert roles.assign(3, wants_observer=False) == "observer"
    assert roles.is_operator(2) and not roles.is_operator(3) and not roles.is_operator(None)
    assert roles.counts() == (3, 2)
    roles.release(2)
    assert not roles.is_operator(2)
    assert roles.assign(4, wants_observer=False) == "operator"  # operator's seat is free again


def test_stage_views_follow_the_scripts():
    from woz_console.stages import default_stage_dir, load_stages
    stages = load_stages(default_stage_dir())
    views = stage_views(stages)
    assert [v.stage_id for v in views] == [s.id for s in sorted(stages, key=lambda s: s.order)]
    total = sum(len(v.behaviours) for v in views)
    assert total == sum(len(s.behaviours) for s in stages) > 0
    for v in views:
        for b in v.behaviours:
            assert b.hotkey is None or b.hotkey == b.hotkey.upper() or len(b.hotkey) > 1


def test_panels_render_estop_stale_and_levels():
    html_now = now_html(ConsoleView(runner=RunnerView(estop=True, estop_reason="stale_feed"), sensor_state="stale"))
    assert "E-STOPPED" in html_now and "STALE" in html_now
    assert "—" in level_html(None, held_s=0.0, static_now=False)
    strip = strip_html([StaticPoseEntry(3, 1.0, 5.0, 9.0, "II", 4, "instruction", 0.0)])
    assert "II" in strip and "instruction" in strip and "8 s" in strip


def test_analysis_age_tag_only_when_boxes_are_older_and_jpeg_round_trip():
    from woz_console.gui.feeds import draw_analysis_age, encode_jpeg
    rgb = np.full((480, 640, 3), 128, np.uint8)
    same = draw_analysis_age(rgb.copy(), 10, 0, 0.0)
    assert (same == 128).all(), "no tag when the boxes are from the shown frame"
    tagged = draw_analysis_age(rgb.copy(), 10, 3, 99.0)
    corner = tagged[460:480, 0:120]
    assert (corner == 0).any() and (corner > 200).any(), "dark tag with light text, bottom-left"
    assert (tagged[0:400] == 128).all(), "nothing drawn elsewhere"
    back = cv2.imdecode(np.frombuffer(encode_jpeg(tagged, 75), np.uint8), cv2.IMREAD_COLOR)[:, :, ::-1]
    assert back.shape == rgb.shape and abs(int(back[200, 300].mean()) - 128) <= 3


def test_floor_grid_is_plain_segments_on_the_floor_every_half_metre():
    from woz_console.gui.scene3d import SceneConfig, floor_grid_segments
    seg = floor_grid_segments(SceneConfig())
    assert seg.shape == (34, 2, 3)  # 17 lines each way: -4 .. 4 m in 0.5 m steps
    assert np.all(seg[..., 2] == 0.0)  # z = 0 is the floor in the console's world frame
    xs = sorted({float(x) for x in seg[:17, 0, 0]})
    assert xs[0] == -4.0 and xs[-1] == 4.0 and np.allclose(np.diff(xs), 0.5)
    assert seg[:, :, 1].min() == -2.0 and seg[:, :, 1].max() == 6.0  # 8 m deep, centred 2 m in front
