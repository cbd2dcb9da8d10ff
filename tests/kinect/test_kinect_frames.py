"""Pairing depth and colour frames from the two streams by arrival time."""

from kinect_io.kinect.frames import FramePairer
from kinect_io.kinect.packets import BAYER_640, DEPTH_11BIT, RawFrame


def _d(ts):
    return RawFrame(DEPTH_11BIT, b"", ts, 242, 0)


def _c(ts):
    return RawFrame(BAYER_640, b"", ts, 162, 0)


def test_pairs_nearest_partner_for_any_phase():
    for phase in (0.0, 0.005, 0.016, 0.030):
        p, pairs = FramePairer(), []
        for i in range(10):
            t = i / 30
            for frame, at in sorted([(_d(i), t), (_c(i), t + phase)], key=lambda x: x[1]):
                pair = p.push(frame, at)
                if pair:
                    pairs.append(pair)
        assert len(pairs) >= 9, phase
        for pr in pairs:
            assert pr.depth.spec is DEPTH_11BIT and pr.color.spec is BAYER_640
            assert abs(pr.depth.timestamp - pr.color.timestamp) <= 1  # never a stale partner


def test_lost_colour_frame_is_not_reused():
    p = FramePairer()
    assert p.push(_c(0), 0.000) is None
    assert p.push(_d(0), 0.002).color.timestamp == 0
    # colour frame 1 lost: depth 1 waits, then is replaced by depth 2, which pairs with colour 2
    assert p.push(_d(1), 0.035) is None
    assert p.push(_d(2), 0.068) is None and p.unpaired == 1
    pair = p.push(_c(2), 0.070)
    assert pair.depth.timestamp == 2 and pair.color.timestamp == 2 and pair.t_s == 0.068
