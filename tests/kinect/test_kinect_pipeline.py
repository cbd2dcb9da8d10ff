"""Packets from the simulated device -> RGBDFrame -> the paper's pipeline (when it has landed)."""

import pytest

from kinect_io.device import DeviceConfig, KinectSource, _fake_connector


def test_device_frames_run_through_the_pipeline():
    pipeline_mod = pytest.importorskip("woz_console.perception.pipeline")
    from kinect_io.frames import KINECT_V1_INTRINSICS
    from kinect_io.usb.fake import scene_from_source

    # a synthetic person, un-registered, quantised to raw disparity, packed, sent as packets
    src = KinectSource(_fake_connector(realtime=False, scene=scene_from_source("synthetic")),
                       intrinsics=KINECT_V1_INTRINSICS, config=DeviceConfig(poll_s=0.01))
    try:
        pipeline = pipeline_mod.Pipeline()
        it = iter(src)
        results = [pipeline.process(next(it)) for _ in range(4)]
        assert [r.index for r in results] == [0, 1, 2, 3]
        # the person survives the trip through the device format: the pipeline finds a foreground
        fg = results[-1].foreground
        assert fg.found and int(fg.mask.sum()) > 2000 and 1.0 < fg.person_depth_m < 3.6, (fg.reason, results[-1].status)
    finally:
        src.close()
