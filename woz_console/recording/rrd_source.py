"""RrdSource (`rrd:FILE`): replay a woz-console recording's colour + depth frames through the pipeline again.

FILE is the recording's first file (X.rrd); its later segments (X.part002.rrd, ...) are read too.

Depth is recorded only every Nth frame (RecorderConfig.depth_every_n, 2 fps by default at 30 fps
input) and on every static-pose check, so a replay yields exactly the frames that have depth,
at their original source timestamps: its nominal rate is the logged depth rate, not the
camera's. Static-pose timing is time-based (paper II-E, timestamps), so a 4 s hold is still a
4 s hold, seen at the lower rate.
"""

from __future__ import annotations

import statistics
from pathlib import Path
from typing import Iterator

from kinect_io.errors import SourceError
from kinect_io.frames import CameraIntrinsics, RGBDFrame
from kinect_io.source import FrameSource
from woz_console.recording import entities as E
from woz_console.recording.reader import _column, decode_jpeg, iter_segments, read_recording
from woz_console.recording.recorder import decode_depth_png


class RrdSource(FrameSource):
    """Frames of a recording that have both colour and depth, in frame order."""

    kind = "file"

    def __init__(self, arg: str | Path, *, realtime: bool = True, loop: bool = False,
                 intrinsics: CameraIntrinsics | None = None) -> None:
        super().__init__(realtime=realtime, loop=loop)
        self.path = Path(arg)
        self.description = f"rrd:{self.path}"
        try:
            recording = read_recording(self.path)
        except SourceError:
            raise
        except Exception as exc:  # InputError from the reader: re-raise as a source problem
            raise SourceError(str(exc)) from None
        self.recording = recording
        self._intrinsics = intrinsics or recording.intrinsics
        rgb = set(recording.frame_indices)
        self._indices = [i for i in recording.depth_indices if i in rgb]
        if not self._indices:
            raise SourceError(f"{self.path}: the recording has no frames with both colour and depth to replay")
        times = dict(zip(recording.frame_indices, recording.frame_times_s))
        self._times = [times[i] for i in self._indices]
        gaps = [b - a for a, b in zip(self._times, self._times[1:]) if b > a]
        self._fps = 1.0 / statistics.median(gaps) if gaps else 1.0

    @property
    def nominal_fps(self) -> float:
        return self._fps

    @property
    def intrinsics(self) -> CameraIntrinsics:
        return self._intrinsics

    def __len__(self) -> int:
        return len(self._indices)

    def _frames(self) -> Iterator[RGBDFrame]:
        want = set(self._indices)
        rgb: dict[int, bytes] = {}
        depth: dict[int, tuple[float, bytes]] = {}
        ready: dict[int, RGBDFrame] = {}
        order = iter(self._indices)
        next_i = next(order, None)
        for _segment, reader, _ in iter_segments(self.path):  # a long session is several files
            for chunk in reader.stream().filter(content=[f"/{E.RGB}", f"/{E.DEPTH}"]):
                entity = chunk.entity_path.lstrip("/")
                batch = chunk.to_record_batch()
                idx, ts = _column(batch, E.TL_FRAME), _column(batch, E.TL_SOURCE)
                col = "EncodedImage:blob" if entity == E.RGB else "EncodedDepthImage:blob"
                if idx is None or ts is None or col not in batch.schema.names:
                    continue
                blobs = batch.column(col)
                for r, (i, t) in enumerate(zip(idx, ts)):
                    i = int(i)
                    if i not in want:
                        continue
                    cell = blobs[r].as_py()
                    if not cell:
                        continue
                    if entity == E.RGB:
                        rgb[i] = bytes(cell[0])
                    else:
                        depth[i] = (float(t), bytes(cell[0]))
                    if i in rgb and i in depth:
                        t_s, d = depth.pop(i)
                        ready[i] = self._frame(i, t_s, rgb.pop(i), d)
                # yield in frame order as soon as the next one is complete
                while next_i is not None and next_i in ready:
                    yield ready.pop(next_i)
                    next_i = next(order, None)
        for i in sorted(ready):  # out-of-order leftovers (never expected)
            yield ready[i]

    def _frame(self, index: int, t_s: float, rgb_jpeg: bytes, depth_png: bytes) -> RGBDFrame:
        rgb = decode_jpeg(rgb_jpeg)
        depth_m = decode_depth_png(depth_png)
        intr = self._intrinsics
        if rgb.shape != (intr.height, intr.width, 3) or depth_m.shape != (intr.height, intr.width):
            raise SourceError(f"{self.path}: frame {index} is {rgb.shape[1]}x{rgb.shape[0]}, but the "
                              f"intrinsics say {intr.width}x{intr.height} (pass matching --intrinsics)")
        return RGBDFrame(rgb, depth_m, t_s, index, intr)
