"""The synthetic FrameSource: `open_synthetic("SCENARIO?key=value")` -> rendered frames with truth."""

from __future__ import annotations

import dataclasses
from typing import Iterator

from kinect_io.frames import CameraIntrinsics, RGBDFrame
from kinect_io.source import FrameSource
from kinect_io.synthetic.scenarios import build_scenario, parse_spec
from kinect_io.synthetic.scene import DEFAULT_RENDER, SceneRenderer
from kinect_io.synthetic.timeline import Scenario


class SyntheticSource(FrameSource):
    """Frames of a synthetic scenario at 30 fps, each with GroundTruth.

    Frame i is a pure function of (scenario, seed, i): same spec -> identical arrays. The
    study scenario is endless (it repeats) unless `duration_s` is given; the others end
    (and repeat only with loop=True).
    """

    kind = "synthetic"

    def __init__(self, scenario: Scenario, *, realtime: bool = True, loop: bool = False,
                 description: str = "") -> None:
        super().__init__(realtime=realtime, loop=loop)
        self.scenario = scenario
        misreg = int(scenario.meta.get("misreg_px", 0))
        render = dataclasses.replace(DEFAULT_RENDER, colour_offset_px=(misreg, misreg)) if misreg else DEFAULT_RENDER
        self.renderer = SceneRenderer(scenario, render=render)
        self.description = description or f"synthetic:{scenario.name}?seed={scenario.seed}"
        stop = scenario.meta.get("stop_after_s")
        if stop is not None:
            self._n: int | None = int(round(float(stop) * scenario.fps))
        else:
            self._n = scenario.n_frames

    @property
    def nominal_fps(self) -> float:
        return self.scenario.fps

    @property
    def intrinsics(self) -> CameraIntrinsics:
        return self.scenario.camera.intrinsics

    def __len__(self) -> int:
        if self._n is None:
            raise TypeError(f"{self.description} is endless (give ?duration_s=S for a fixed length)")
        return self._n

    @property
    def endless(self) -> bool:
        return self._n is None

    def read_frame(self, index: int) -> RGBDFrame:
        """Frame ``index`` directly (random access; deterministic)."""
        return self.renderer.render(index)

    def _frames(self) -> Iterator[RGBDFrame]:
        i = 0
        while (self._n is None or i < self._n) and not self._closed:
            yield self.renderer.render(i)
            i += 1


def open_synthetic(arg: str | None = None, *, realtime: bool = True, loop: bool = False,
                   intrinsics: CameraIntrinsics | None = None) -> SyntheticSource:
    """Open ``synthetic[:SCENARIO[?key=value&...]]`` (see kinect_io.synthetic.SCENARIOS / KEYS).

    Raises SourceError naming an unknown scenario or key and listing the valid ones.
    """
    name, _ = parse_spec(arg)
    scenario = build_scenario(arg, intrinsics)
    desc = f"synthetic:{arg}" if arg else "synthetic:study"
    return SyntheticSource(scenario, realtime=realtime, loop=loop, description=desc)
