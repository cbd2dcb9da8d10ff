"""TUM RGB-D recordings: `TumSource` plays them, `TumWriter` writes them.

Layout (https://cvg.cit.tum.de/data/datasets/rgbd-dataset/file_formats)::

    DIR/rgb.txt, DIR/depth.txt   "# comment" lines, then "<timestamp> <relative path>"
    DIR/rgb/<t>.png              8-bit colour
    DIR/depth/<t>.png            16-bit, value = depth in metres x 5000, 0 = no reading
    DIR/intrinsics.json|.toml    optional (ours): fx, fy, cx, cy, width, height

Colour and depth are associated like TUM's ``associate.py``: one-to-one, nearest timestamps
first, at most ``max_dt_s`` (20 ms) apart. A frame's ``t_s`` is its colour timestamp.

Broken input — what happens (each case is tested in tests/test_tum.py):

=====================================  ======================================================
missing directory, empty directory     SourceError naming the directory
missing rgb.txt or depth.txt           SourceError naming the missing file
index with no entries                  SourceError naming the file
garbage line in an index               SourceError naming file and line number
unsorted timestamps in an index        sorted, with one warning (order carries no meaning:
                                       the files are named by timestamp)
duplicate timestamp in an index        the later line is skipped, warned, counted
                                       (``skipped_duplicates``): which image is right is
                                       unknowable, the first is kept
colour without depth within 20 ms      colour frame skipped, warned, counted
                                       (``skipped_unmatched``)
image file listed but missing          frame skipped, warned, counted (``skipped_unreadable``)
truncated / undecodable PNG            frame skipped, warned, counted (``skipped_unreadable``)
depth PNG not 16-bit single channel    SourceError naming the file (the whole recording is
                                       then in another format — every frame would be wrong)
colour not 8-bit 3/4-channel, or       SourceError naming the file and the expected size
size differs from the intrinsics       (pass the right intrinsics file)
bad intrinsics file                    InputError naming the file and field
=====================================  ======================================================
"""

from __future__ import annotations

import json
import logging
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Sequence

import cv2
import numpy as np

from kinect_io.errors import InputError, SourceError
from kinect_io.frames import KINECT_V1_INTRINSICS, CameraIntrinsics, RGBDFrame
from kinect_io.source import FrameSource

log = logging.getLogger(__name__)

#: TUM depth PNG scale: stored value = metres x DEPTH_SCALE
DEPTH_SCALE = 5000.0
#: TUM's associate.py default maximum colour/depth time difference
MAX_ASSOCIATION_DT_S = 0.02
INTRINSICS_FILES = ("intrinsics.json", "intrinsics.toml")


@dataclass(frozen=True)
class IndexEntry:
    t_s: float
    path: Path
    line: int  # 1-based line in the index file


class UnreadableFrame(SourceError):
    """One frame's file is missing or cannot be decoded; players skip it and count it."""


def read_index(index_path: Path) -> tuple[list[IndexEntry], int]:
    """Parse a TUM index file -> (entries sorted by time, number of duplicate lines dropped).

    Raises SourceError for a missing file, a malformed line or an index without entries.
    """
    try:
        text = index_path.read_text(encoding="utf-8", errors="replace")
    except FileNotFoundError:
        raise SourceError(f"{index_path}: missing (a TUM recording needs rgb.txt and depth.txt)") from None
    except OSError as exc:
        raise SourceError(f"{index_path}: cannot read ({exc.strerror})") from None
    entries: list[IndexEntry] = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        parts = line.split()
        try:
            t_s = float(parts[0])
            ok = len(parts) >= 2 and math.isfinite(t_s)
        except ValueError:
            ok = False
        if not ok:
            shown = line if len(line) <= 60 else line[:57] + "..."
            raise SourceError(f"{index_path} line {lineno}: expected '<timestamp> <relative path>', got {shown!r}")
        entries.append(IndexEntry(t_s, index_path.parent / parts[1], lineno))
    if not entries:
        raise SourceError(f"{index_path}: no frames listed (only comments or blank lines)")
    if any(b.t_s < a.t_s for a, b in zip(entries, entries[1:])):
        log.warning("%s: timestamps are not in order; playing them sorted by time", index_path)
        entries.sort(key=lambda e: e.t_s)  # stable: the first of equal timestamps stays first
    kept = [entries[0]]
    duplicates = 0
    for e in entries[1:]:
        if e.t_s == kept[-1].t_s:
            duplicates += 1
            log.warning("%s line %d: duplicate timestamp %.6f (first at line %d); skipped",
                        index_path, e.line, e.t_s, kept[-1].line)
        else:
            kept.append(e)
    return kept, duplicates


def associate_nearest(t_color_s: Sequence[float], t_depth_s: Sequence[float],
                      max_dt_s: float = MAX_ASSOCIATION_DT_S) -> list[tuple[int, int]]:
    """One-to-one colour/depth matches, nearest first, at most ``max_dt_s`` apart.

    Returns (colour index, depth index) pairs sorted by colour index. Same rule as the TUM
    benchmark's associate.py: candidate pairs sorted by |dt|, each frame used once.
    """
    tc = np.asarray(t_color_s, dtype=np.float64)
    td = np.asarray(t_depth_s, dtype=np.float64)
    if tc.size == 0 or td.size == 0:
        return []
    lo = np.searchsorted(td, tc - max_dt_s, side="left")
    hi = np.searchsorted(td, tc + max_dt_s, side="right")
    candidates = [(abs(tc[i] - td[j]), i, j) for i in range(tc.size) for j in range(lo[i], hi[i])
                  if abs(tc[i] - td[j]) <= max_dt_s]
    candidates.sort()
    used_c: set[int] = set()
    used_d: set[int] = set()
    pairs = []
    for _, i, j in candidates:
        if i not in used_c and j not in used_d:
            used_c.add(i)
            used_d.add(j)
            pairs.append((int(i), int(j)))
    pairs.sort()
    return pairs


def find_intrinsics_file(directory: Path) -> Path | None:
    for name in INTRINSICS_FILES:
        if (directory / name).is_file():
            return directory / name
    return None


def load_intrinsics(path: Path) -> CameraIntrinsics:
    """CameraIntrinsics.from_file, with the file named in every error."""
    try:
        return CameraIntrinsics.from_file(path)
    except InputError as exc:
        msg = str(exc)
        raise InputError(msg if str(path) in msg else f"{path}: {msg}") from None


def _png_complete(data: bytes) -> bool:
    # A PNG ends with the IEND chunk; a file cut short anywhere loses it. Checked explicitly
    # because a decoder may return a partly filled image for a truncated file.
    return data[:8] == b"\x89PNG\r\n\x1a\n" and data[-12:-4] == b"\x00\x00\x00\x00IEND"


def _read_image_bytes(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise UnreadableFrame(f"{path}: missing") from None
    except OSError as exc:
        raise UnreadableFrame(f"{path}: cannot read ({exc.strerror})") from None


def _decode(path: Path) -> np.ndarray:
    data = _read_image_bytes(path)
    if path.suffix.lower() == ".png" and not _png_complete(data):
        raise UnreadableFrame(f"{path}: truncated or not a PNG")
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise UnreadableFrame(f"{path}: cannot decode image")
    return img


def read_color(path: Path, intrinsics: CameraIntrinsics) -> np.ndarray:
    """Colour image file -> (H, W, 3) uint8 RGB checked against the intrinsics' size."""
    img = _decode(path)
    if img.dtype != np.uint8 or img.ndim != 3 or img.shape[2] not in (3, 4):
        chans = 1 if img.ndim == 2 else img.shape[2]
        raise SourceError(f"{path}: colour must be 8-bit RGB, got {img.dtype} with {chans} channel(s)")
    h, w = intrinsics.height, intrinsics.width
    if img.shape[:2] != (h, w):
        raise SourceError(f"{path}: colour is {img.shape[1]}x{img.shape[0]} but the intrinsics say {w}x{h} "
                          "(pass an intrinsics file that matches the recording)")
    code = cv2.COLOR_BGR2RGB if img.shape[2] == 3 else cv2.COLOR_BGRA2RGB
    return cv2.cvtColor(img, code)


def read_depth_png(path: Path, intrinsics: CameraIntrinsics) -> np.ndarray:
    """TUM depth PNG -> (H, W) float32 metres (0 = no reading)."""
    img = _decode(path)
    if img.dtype != np.uint16 or img.ndim != 2:
        bits = img.dtype.itemsize * 8
        chans = 1 if img.ndim == 2 else img.shape[2]
        raise SourceError(f"{path}: depth must be a 16-bit single-channel PNG (metres x 5000), "
                          f"got {bits}-bit with {chans} channel(s)")
    h, w = intrinsics.height, intrinsics.width
    if img.shape != (h, w):
        raise SourceError(f"{path}: depth is {img.shape[1]}x{img.shape[0]} but the colour/intrinsics are {w}x{h}")
    return img.astype(np.float32) / np.float32(DEPTH_SCALE)


class PairedRecording(FrameSource):
    """A recording of colour and depth files paired by nearest timestamp (TUM and fakenect).

    Subclasses call `_pair` once from __init__ and implement `read_frame(i)`; a frame whose file
    is unreadable is skipped, logged and counted, and delivered indices stay consecutive.
    """

    kind = "file"
    directory: Path
    _intrinsics: CameraIntrinsics
    skipped_duplicates = 0
    skipped_unreadable = 0
    skipped_unmatched = 0

    def _open_directory(self, arg: str | Path, *, scheme: str, example: str, expected: str) -> None:
        """Set ``directory`` and ``description`` from the spec's argument; SourceError if it is no directory."""
        if not str(arg).strip():
            raise SourceError(f"{scheme}: needs a directory, e.g. {scheme}:{example}")
        self.directory = Path(arg).expanduser()
        if not self.directory.is_dir():
            what = "no such directory" if not self.directory.exists() else "not a directory"
            raise SourceError(f"{self.directory}: {what} (expected {expected})")
        self.description = f"{scheme}:{self.directory}"

    def _pair(self, color: Sequence, depth: Sequence, max_dt_s: float) -> None:
        pairs = associate_nearest([e.t_s for e in color], [e.t_s for e in depth], max_dt_s)
        self.skipped_unmatched = len(color) - len(pairs)
        if self.skipped_unmatched:
            log.warning("%s: %d of %d colour frames have no depth within %.0f ms; skipped",
                        self.directory, self.skipped_unmatched, len(color), max_dt_s * 1000)
        self._pairs = [(color[i], depth[j]) for i, j in pairs]
        if not self._pairs:
            raise SourceError(f"{self.directory}: no colour frame has a depth frame within "
                              f"{max_dt_s * 1000:.0f} ms ({len(color)} colour, {len(depth)} depth)")

    @property
    def skipped(self) -> int:
        """All frames skipped so far (unmatched + duplicates + unreadable)."""
        return self.skipped_unmatched + self.skipped_duplicates + self.skipped_unreadable

    def __len__(self) -> int:
        return len(self._pairs)

    @property
    def timestamps_s(self) -> list[float]:
        return [c.t_s for c, _ in self._pairs]

    @property
    def nominal_fps(self) -> float:
        t = np.asarray(self.timestamps_s)
        if t.size < 2:
            return 30.0
        period = float(np.median(np.diff(t)))
        return 1.0 / period if period > 0 else 30.0

    @property
    def intrinsics(self) -> CameraIntrinsics:
        return self._intrinsics

    def read_frame(self, i: int) -> RGBDFrame:  # pragma: no cover - abstract
        raise NotImplementedError

    def _frames(self) -> Iterator[RGBDFrame]:
        index = 0
        for i in range(len(self._pairs)):
            try:
                frame = self.read_frame(i)
            except UnreadableFrame as exc:
                self.skipped_unreadable += 1
                log.warning("%s; frame skipped", exc)
                continue
            # indices count delivered frames, so they stay consecutive across skips
            yield RGBDFrame(frame.rgb, frame.depth_m, frame.t_s, index, frame.intrinsics)
            index += 1


class TumSource(PairedRecording):
    """Plays a TUM RGB-D directory (see the module docstring for the layout and error cases).

    Args:
        arg: the recording directory.
        realtime: pace frames by their timestamps (False = as fast as possible).
        loop: start again at the end (timestamps and indices keep increasing).
        intrinsics: override; else DIR/intrinsics.json|.toml; else Kinect v1 defaults.
        max_dt_s: maximum colour/depth time difference for a match.
    """

    def __init__(self, arg: str | Path, *, realtime: bool = True, loop: bool = False,
                 intrinsics: CameraIntrinsics | None = None,
                 max_dt_s: float = MAX_ASSOCIATION_DT_S) -> None:
        super().__init__(realtime=realtime, loop=loop)
        self._open_directory(arg, scheme="tum", example="/data/rgbd_dataset_freiburg1_xyz",
                             expected="a TUM RGB-D recording")
        if not (self.directory / "rgb.txt").exists() and not (self.directory / "depth.txt").exists():
            raise SourceError(f"{self.directory}: not a TUM recording (no rgb.txt / depth.txt)")
        if intrinsics is None:
            found = find_intrinsics_file(self.directory)
            intrinsics = load_intrinsics(found) if found else KINECT_V1_INTRINSICS
        self._intrinsics = intrinsics
        color, dup_c = read_index(self.directory / "rgb.txt")
        depth, dup_d = read_index(self.directory / "depth.txt")
        self.skipped_duplicates = dup_c + dup_d
        self.skipped_unreadable = 0
        self._pair(color, depth, max_dt_s)

    def read_frame(self, i: int) -> RGBDFrame:
        """Frame ``i`` (0-based) of one pass; raises UnreadableFrame for a missing/corrupt file."""
        color, depth = self._pairs[i]
        rgb = read_color(color.path, self._intrinsics)
        depth_m = read_depth_png(depth.path, self._intrinsics)
        return RGBDFrame(rgb, depth_m, color.t_s, i, self._intrinsics)


# Fast lossless PNG for a 30 fps recorder: zlib level 1 with the SUB filter only encodes
# 640x480 colour about 1.7x and depth about 3x faster than level 1 with adaptive filters.
_PNG_FAST = [cv2.IMWRITE_PNG_COMPRESSION, 1]
if hasattr(cv2, "IMWRITE_PNG_FILTER"):
    _PNG_FAST += [cv2.IMWRITE_PNG_FILTER, cv2.IMWRITE_PNG_FILTER_SUB]

_RGB_HEADER = "# color images\n# file: '{name}'\n# timestamp filename\n"
_DEPTH_HEADER = "# depth maps\n# file: '{name}'\n# timestamp filename\n"
_OWNED = ("rgb.txt", "depth.txt", "intrinsics.json")


class TumWriter:
    """Writes RGBDFrames as a TUM RGB-D directory, readable by `TumSource` and TUM's tools.

    Each frame is flushed to disk (images, then both index lines) before ``write`` returns,
    so a crash loses at most the frame being written. Depth beyond 65535/5000 = 13.1 m
    cannot be stored and is written as 0 (no reading).

    Args:
        out_dir: created if missing. If it already holds a recording, InputError unless
            ``overwrite`` (which removes only the files this writer creates).
    """

    def __init__(self, out_dir: str | Path, *, overwrite: bool = False) -> None:
        self.out_dir = Path(out_dir)
        existing = [n for n in _OWNED + ("intrinsics.toml",) if (self.out_dir / n).exists()]
        if existing and not overwrite:
            raise InputError(f"{self.out_dir}: already holds a recording ({', '.join(existing)}); "
                             "choose another directory or pass overwrite")
        try:
            if overwrite:
                for name in existing:
                    (self.out_dir / name).unlink()
                for sub in ("rgb", "depth"):
                    for png in (self.out_dir / sub).glob("*.png"):
                        png.unlink()
            (self.out_dir / "rgb").mkdir(parents=True, exist_ok=True)
            (self.out_dir / "depth").mkdir(parents=True, exist_ok=True)
            self._rgb_index = open(self.out_dir / "rgb.txt", "w", encoding="utf-8")
            self._depth_index = open(self.out_dir / "depth.txt", "w", encoding="utf-8")
        except OSError as exc:
            raise InputError(f"{self.out_dir}: cannot create recording ({exc.strerror})") from None
        self._rgb_index.write(_RGB_HEADER.format(name=self.out_dir.name))
        self._depth_index.write(_DEPTH_HEADER.format(name=self.out_dir.name))
        self._intrinsics: CameraIntrinsics | None = None
        self._last_name: str | None = None
        self.frames_written = 0

    def write(self, frame: RGBDFrame) -> None:
        if self._rgb_index.closed:
            raise InputError(f"{self.out_dir}: writer is closed")
        if self._intrinsics is None:
            self._intrinsics = frame.intrinsics
            (self.out_dir / "intrinsics.json").write_text(json.dumps(frame.intrinsics.to_dict(), indent=2) + "\n")
        elif frame.intrinsics != self._intrinsics:
            raise InputError(f"{self.out_dir}: frame {frame.index} has different intrinsics from the first "
                             "frame; a TUM directory holds one camera")
        name = f"{frame.t_s:.6f}"
        if self._last_name is not None and float(name) <= float(self._last_name):
            raise InputError(f"{self.out_dir}: frame {frame.index} at t={name} s is not after the previous "
                             f"frame (t={self._last_name} s); TUM files are named by timestamp")
        depth = np.asarray(frame.depth_m, dtype=np.float64)
        stored = np.rint(np.where(np.isfinite(depth) & (depth > 0), depth, 0.0) * DEPTH_SCALE)
        stored[stored > 65535] = 0
        rgb_rel, depth_rel = f"rgb/{name}.png", f"depth/{name}.png"
        params = _PNG_FAST
        ok = cv2.imwrite(str(self.out_dir / rgb_rel), cv2.cvtColor(frame.rgb, cv2.COLOR_RGB2BGR), params)
        ok = ok and cv2.imwrite(str(self.out_dir / depth_rel), stored.astype(np.uint16), params)
        if not ok:
            raise InputError(f"{self.out_dir}: cannot write frame images (disk full or not writable?)")
        self._rgb_index.write(f"{name} {rgb_rel}\n")
        self._depth_index.write(f"{name} {depth_rel}\n")
        self._rgb_index.flush()
        self._depth_index.flush()
        self._last_name = name
        self.frames_written += 1

    def close(self) -> None:
        for f in (self._rgb_index, self._depth_index):
            if not f.closed:
                f.close()

    def __enter__(self) -> "TumWriter":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

