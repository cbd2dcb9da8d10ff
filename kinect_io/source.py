"""The FrameSource interface and `open_source(spec)`, which names every kind of source."""

from __future__ import annotations

import importlib
import time
from abc import ABC, abstractmethod
from pathlib import Path
from typing import Callable, Iterator

from kinect_io.errors import SourceError
from kinect_io.frames import CameraIntrinsics, RGBDFrame

# Real-time playback falls behind by at most this before it re-anchors its clock (ours: a few
# frame periods; beyond it a burst of stale frames would flood a live consumer).
MAX_PLAYBACK_LAG_S = 0.25


class FrameSource(ABC):
    """A stream of RGBDFrames: synthetic, a recording on disk, or the device.

    Iterate it for frames (``for frame in source``); use it as a context manager or call
    ``close()``. File sources are paced in real time by their timestamps unless opened with
    ``realtime=False`` (the CLI's ``--fast``), and can loop.
    """

    #: "synthetic", "file" or "device" — what the console shows as the source kind.
    kind: str = "file"
    #: a one-line description for the status panel and recordings, e.g. "tum:/data/s1".
    description: str = ""

    @property
    def is_live(self) -> bool:
        """True for sources that produce frames as time passes (device, synthetic)."""
        return self.kind != "file"

    @property
    @abstractmethod
    def nominal_fps(self) -> float:
        """Nominal frame rate (frames per second)."""

    @property
    @abstractmethod
    def intrinsics(self) -> CameraIntrinsics:
        """Intrinsics of the frames this source yields."""

    @abstractmethod
    def _frames(self) -> Iterator[RGBDFrame]:
        """Yield frames once, unpaced (pacing and looping are done by `frames`)."""

    def __len__(self) -> int:  # pragma: no cover - overridden by finite sources
        raise TypeError(f"{type(self).__name__} has no fixed length")

    def __init__(self, *, realtime: bool = True, loop: bool = False) -> None:
        self.realtime = realtime
        self.loop = loop
        self._closed = False

    def frames(self) -> Iterator[RGBDFrame]:
        """Yield frames, paced by timestamps when ``realtime`` and repeated when ``loop``.

        When looping, timestamps and indices keep increasing across passes so downstream
        time-based logic (static-pose timing) never sees time go backwards.
        """
        t_offset = 0.0
        i_offset = 0
        # One wall-clock anchor for all passes: the looped timestamps keep increasing, so
        # the pass boundary is paced like any other frame gap.
        t_wall0 = t_src0 = None
        while not self._closed:
            first_raw_t = last_t = None
            count = 0
            for frame in self._frames():
                if self._closed:
                    return
                if first_raw_t is None:
                    first_raw_t = frame.t_s
                if t_offset or i_offset:
                    frame = RGBDFrame(frame.rgb, frame.depth_m, frame.t_s + t_offset,
                                      frame.index + i_offset, frame.intrinsics, frame.ground_truth)
                if self.realtime:
                    now = time.monotonic()
                    if t_wall0 is None:
                        t_wall0, t_src0 = now, frame.t_s
                    else:
                        delay = (frame.t_s - t_src0) - (now - t_wall0)
                        if delay > 0:
                            time.sleep(delay)
                        elif delay < -MAX_PLAYBACK_LAG_S:
                            # The consumer fell behind (or the source is slower than real time):
                            # playback resumes its pace from here instead of bursting through
                            # the backlog at full speed (which a live consumer would see as a
                            # flood of stale frames). Nothing is skipped.
                            t_wall0 = now - (frame.t_s - t_src0)
                last_t = frame.t_s
                count += 1
                yield frame
            if not self.loop or count == 0:
                return
            # The next pass starts one frame period after this pass's last frame.
            period = 1.0 / self.nominal_fps if self.nominal_fps > 0 else 1.0 / 30.0
            t_offset = last_t + period - first_raw_t
            i_offset += count

    __iter__ = frames

    def close(self) -> None:
        self._closed = True

    def __enter__(self) -> "FrameSource":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# scheme -> "module:function"; factories take (argument, **options) and return a FrameSource.
# Imported lazily so that, e.g., the USB stack or rerun load only when asked for.
_SCHEMES: dict[str, str] = {
    "synthetic": "kinect_io.synthetic:open_synthetic",
    "tum": "kinect_io.tum:TumSource",
    "fakenect": "kinect_io.fakenect:FakenectSource",
    "kinect": "kinect_io.device:open_kinect",
    "rrd": "woz_console.recording.rrd_source:RrdSource",
}


def _factory(scheme: str) -> Callable[..., FrameSource]:
    target = _SCHEMES[scheme]
    module_name, func_name = target.split(":")
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name and module_name.startswith(exc.name):
            raise SourceError(f"source '{scheme}:' is not available in this build ({module_name} missing)") from None
        raise
    return getattr(module, func_name)


def detect_directory_format(path: Path) -> str:
    """'tum' or 'fakenect' for a recording directory; SourceError if neither."""
    if not path.exists():
        raise SourceError(f"{path}: no such directory")
    if not path.is_dir():
        raise SourceError(f"{path}: not a directory (expected a TUM or fakenect recording)")
    if (path / "INDEX.txt").is_file():
        return "fakenect"
    if (path / "rgb.txt").is_file() or (path / "depth.txt").is_file():
        return "tum"
    raise SourceError(f"{path}: not a recording (no rgb.txt/depth.txt for TUM, no INDEX.txt for fakenect)")


def open_source(spec: str, *, realtime: bool = True, loop: bool = False,
                intrinsics: CameraIntrinsics | None = None) -> FrameSource:
    """Open a frame source from a spec string.

    Specs: ``synthetic`` or ``synthetic:SCENARIO``; ``tum:DIR``; ``fakenect:DIR``;
    ``kinect`` (the device); ``rrd:FILE`` (a woz-console recording); or a plain
    directory, whose format is detected.

    Args:
        realtime: pace frames by their timestamps (False = as fast as possible).
        loop: restart file sources at their end.
        intrinsics: override the source's intrinsics (e.g. from ``--intrinsics FILE``).
    """
    spec = spec.strip()
    if not spec:
        raise SourceError("empty source spec; use synthetic[:SCENARIO], tum:DIR, fakenect:DIR, kinect or rrd:FILE")
    scheme, sep, arg = spec.partition(":")
    if scheme not in _SCHEMES or (len(scheme) == 1 and sep):  # "C:\..." is a path, not a scheme
        path = Path(spec).expanduser()
        if sep and not path.exists() and scheme.isidentifier():
            raise SourceError(f"unknown source '{scheme}:' in {spec!r}; use synthetic[:SCENARIO], tum:DIR, "
                              "fakenect:DIR, kinect, rrd:FILE or a recording directory")
        scheme, arg = detect_directory_format(path), str(path)
    factory = _factory(scheme)
    return factory(arg, realtime=realtime, loop=loop, intrinsics=intrinsics)
