"""libfreenect "fakenect" record dumps: `FakenectSource` plays them, `FakenectWriter` writes them.

Format, as libfreenect's ``fakenect/record.c`` writes it and ``fakenect/fakenect.c`` reads it::

    DIR/INDEX.txt                      one file name per line, in arrival order
    DIR/r-<time>-<ts>.ppm              colour: "P6 640 480 255\\n" + 640*480*3 bytes RGB
    DIR/d-<time>-<ts>.pgm              depth: "P5 640 480 65535\\n" + 640*480 uint16 raw
                                       11-bit disparity, LITTLE-endian (the device buffer
                                       as-is, not PGM's big-endian), 2047 = no reading
    DIR/a-<time>-<ts>.dump             accelerometer: the raw freenect_raw_tilt_state
                                       struct (int16 x, y, z counts at 819/g; int8 tilt in
                                       half-degrees; pad; int32 status) = 12 bytes

``<time>`` is the recorder's wall clock (gettimeofday) in seconds, printed with ``%f``
(6 decimals); it is what fakenect paces playback by, and it is our ``t_s``. ``<ts>`` is the
device's 32-bit frame timestamp (``%u``), kept but not used for timing.

Depth is unregistered (the IR camera's view): it is converted with
``registration.raw_to_meters`` and registered to the colour image with
``registration.register_depth_to_color``. Calibration: the ``calibration`` argument, else
DIR/calibration.json|.toml (``DepthCalibration`` keys), else Burrus's Kinect v1 defaults (see
kinect_io/registration.py). Colour intrinsics: the ``intrinsics`` argument, else
DIR/intrinsics.json|.toml, else the calibration's colour intrinsics. Newer libfreenect
records also leave a ``device.json`` with the camera's own registration tables; it is not
used (a different, per-pixel model).

Colour and depth frames are paired one-to-one by nearest ``<time>`` within 20 ms (the two
streams run unsynchronised at 30 Hz, so the nearest partner is at most ~17 ms away).

Broken input — what happens (each case is tested in tests/test_fakenect.py):

=====================================  ======================================================
missing/empty directory, no INDEX.txt  SourceError naming the directory / file
INDEX.txt without frames               SourceError naming it
line not ``[rda]-<time>-<ts>.<ext>``   SourceError naming INDEX.txt and the line number
time going backwards in INDEX.txt      sorted, with one warning
duplicate colour/depth time            later one skipped, warned, counted (``skipped_duplicates``)
colour without depth within 20 ms      skipped, warned, counted (``skipped_unmatched``)
listed file missing / truncated        frame skipped, warned, counted (``skipped_unreadable``)
not a PPM/PGM, wrong size, 8-bit PGM   SourceError naming the file (wrong format/camera)
depth values beyond 11 bits            SourceError naming the file (> 1 % of pixels: most
                                       likely a big-endian PGM written by another tool);
                                       isolated ones read as no reading
accelerometer dump of another size     ignored with one warning (as fakenect does)
=====================================  ======================================================
"""

from __future__ import annotations

import json
import logging
import re
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kinect_io.errors import InputError, SourceError
from kinect_io.frames import CameraIntrinsics, RGBDFrame
from kinect_io.registration import (
    DepthCalibration,
    meters_to_raw,
    raw_to_meters,
    register_depth_to_color,
    unregister_depth_from_color,
)
from kinect_io.tum import (
    MAX_ASSOCIATION_DT_S,
    PairedRecording,
    UnreadableFrame,
    find_intrinsics_file,
    load_intrinsics,
)

log = logging.getLogger(__name__)

_NAME = re.compile(r"^([rda])-(\d+(?:\.\d*)?)-(\d+)\.(ppm|pgm|dump)$")
_EXT = {"r": "ppm", "d": "pgm", "a": "dump"}
CALIBRATION_FILES = ("calibration.json", "calibration.toml")
#: sizeof(freenect_raw_tilt_state) on the usual ABIs: 3 x int16, int8, pad, int32 enum
_TILT_STATE = struct.Struct("<3hbxi")
#: fraction of depth pixels above 11 bits from which a file is rejected as not raw disparity
_MAX_OVER_11BIT = 0.01


@dataclass(frozen=True)
class DumpEntry:
    kind: str  # "r" colour, "d" depth, "a" accelerometer
    t_s: float
    device_timestamp: int
    path: Path
    line: int


@dataclass(frozen=True)
class AccelSample:
    """One accelerometer reading from an a-*.dump file."""

    t_s: float
    accel_counts: tuple[int, int, int]  # x, y, z; 819 counts per g (libfreenect)
    tilt_deg: float
    status: int


def parse_index(directory: Path) -> list[DumpEntry]:
    index = directory / "INDEX.txt"
    try:
        text = index.read_text(encoding="utf-8", errors="replace")
    except FileNotFoundError:
        raise SourceError(f"{index}: missing (a fakenect dump has an INDEX.txt)") from None
    except OSError as exc:
        raise SourceError(f"{index}: cannot read ({exc.strerror})") from None
    entries = []
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        m = _NAME.match(line)
        if not m or _EXT[m.group(1)] != m.group(4):
            shown = line if len(line) <= 60 else line[:57] + "..."
            raise SourceError(f"{index} line {lineno}: expected r-<time>-<ts>.ppm, d-<time>-<ts>.pgm "
                              f"or a-<time>-<ts>.dump, got {shown!r}")
        entries.append(DumpEntry(m.group(1), float(m.group(2)), int(m.group(3)), directory / line, lineno))
    if not any(e.kind in "rd" for e in entries):
        raise SourceError(f"{index}: no colour or depth frames listed")
    return entries


def _sorted_unique(entries: list[DumpEntry], index: Path, what: str) -> tuple[list[DumpEntry], int]:
    if any(b.t_s < a.t_s for a, b in zip(entries, entries[1:])):
        log.warning("%s: %s times go backwards; playing them sorted by time", index, what)
        entries = sorted(entries, key=lambda e: e.t_s)
    kept: list[DumpEntry] = []
    dups = 0
    for e in entries:
        if kept and e.t_s == kept[-1].t_s:
            dups += 1
            log.warning("%s line %d: duplicate %s time %.6f (first at line %d); skipped",
                        index, e.line, what, e.t_s, kept[-1].line)
        else:
            kept.append(e)
    return kept, dups


def parse_pnm(data: bytes, path: Path) -> tuple[bytes, int, int, int, bytes]:
    """PNM bytes -> (magic, width, height, maxval, payload); SourceError if not a PNM."""
    if data[:2] not in (b"P5", b"P6"):
        if not data:
            raise UnreadableFrame(f"{path}: empty file")
        raise SourceError(f"{path}: not a binary PGM/PPM (starts with {data[:8]!r})")
    tokens: list[bytes] = []
    pos = 0
    while len(tokens) < 4:
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b"#":  # comment to end of line
            end = data.find(b"\n", pos)
            pos = len(data) if end < 0 else end + 1
            continue
        start = pos
        while pos < len(data) and not data[pos:pos + 1].isspace():
            pos += 1
        if start == pos or pos - start > 10:
            raise UnreadableFrame(f"{path}: truncated or malformed PNM header")
        tokens.append(data[start:pos])
    pos += 1  # exactly one whitespace byte separates header and raster
    magic = tokens[0]
    try:
        width, height, maxval = (int(t) for t in tokens[1:])
    except ValueError:
        raise SourceError(f"{path}: malformed PNM header {b' '.join(tokens)!r}") from None
    return magic, width, height, maxval, data[pos:]


def _read(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except FileNotFoundError:
        raise UnreadableFrame(f"{path}: missing") from None
    except OSError as exc:
        raise UnreadableFrame(f"{path}: cannot read ({exc.strerror})") from None


def _check_payload(path: Path, payload: bytes, expected: int) -> bytes:
    if len(payload) < expected:
        raise UnreadableFrame(f"{path}: truncated ({len(payload)} of {expected} data bytes)")
    if len(payload) > expected:
        raise SourceError(f"{path}: {len(payload)} data bytes, expected {expected}; not a fakenect frame")
    return payload


def read_ppm_rgb(path: Path, intrinsics: CameraIntrinsics) -> np.ndarray:
    """fakenect colour PPM -> (H, W, 3) uint8 RGB."""
    magic, w, h, maxval, payload = parse_pnm(_read(path), path)
    if magic != b"P6" or maxval != 255:
        raise SourceError(f"{path}: colour must be an 8-bit PPM (P6, maxval 255), got {magic.decode()} maxval {maxval}")
    if (w, h) != (intrinsics.width, intrinsics.height):
        raise SourceError(f"{path}: colour is {w}x{h} but the intrinsics say "
                          f"{intrinsics.width}x{intrinsics.height} (pass matching intrinsics)")
    data = _check_payload(path, payload, w * h * 3)
    return np.frombuffer(data, np.uint8).reshape(h, w, 3).copy()


def read_pgm_raw(path: Path, depth_intrinsics: CameraIntrinsics) -> np.ndarray:
    """fakenect depth PGM -> (H, W) uint16 raw 11-bit disparity (little-endian on disk)."""
    magic, w, h, maxval, payload = parse_pnm(_read(path), path)
    if magic != b"P5" or maxval < 2047:
        bits = "8-bit" if maxval < 256 else f"maxval {maxval}"
        raise SourceError(f"{path}: depth must be a 16-bit PGM of raw 11-bit disparity, got {magic.decode()} {bits}")
    if (w, h) != (depth_intrinsics.width, depth_intrinsics.height):
        raise SourceError(f"{path}: depth is {w}x{h} but the calibration's depth camera is "
                          f"{depth_intrinsics.width}x{depth_intrinsics.height}")
    data = _check_payload(path, payload, w * h * 2)
    raw = np.frombuffer(data, "<u2").reshape(h, w)
    over = np.count_nonzero(raw > 2047)
    if over > _MAX_OVER_11BIT * raw.size:
        raise SourceError(f"{path}: {over} depth values exceed 11 bits — not raw Kinect disparity "
                          "(a big-endian PGM? fakenect stores little-endian)")
    return raw.astype(np.uint16)


def _load_calibration(directory: Path, calibration: DepthCalibration | str | Path | None) -> DepthCalibration:
    if isinstance(calibration, DepthCalibration):
        return calibration
    if calibration is not None:
        return DepthCalibration.from_file(calibration)
    for name in CALIBRATION_FILES:
        if (directory / name).is_file():
            return DepthCalibration.from_file(directory / name)
    return DepthCalibration()


class FakenectSource(PairedRecording):
    """Plays a fakenect dump as registered RGBDFrames (see the module docstring).

    Args:
        arg: the dump directory.
        realtime / loop: as for every file source.
        intrinsics: colour intrinsics override (also the registration target).
        calibration: a DepthCalibration or a calibration file path (overrides DIR's).
    """

    kind = "file"

    def __init__(self, arg: str | Path, *, realtime: bool = True, loop: bool = False,
                 intrinsics: CameraIntrinsics | None = None,
                 calibration: DepthCalibration | str | Path | None = None,
                 max_dt_s: float = MAX_ASSOCIATION_DT_S) -> None:
        super().__init__(realtime=realtime, loop=loop)
        self._open_directory(arg, scheme="fakenect", example="/data/dump1", expected="a fakenect dump")
        self.calibration = _load_calibration(self.directory, calibration)
        if intrinsics is None:
            found = find_intrinsics_file(self.directory)
            intrinsics = load_intrinsics(found) if found else self.calibration.color
        self._intrinsics = intrinsics
        entries = parse_index(self.directory)
        index = self.directory / "INDEX.txt"
        color, dup_c = _sorted_unique([e for e in entries if e.kind == "r"], index, "colour")
        depth, dup_d = _sorted_unique([e for e in entries if e.kind == "d"], index, "depth")
        self._accel_entries = [e for e in entries if e.kind == "a"]
        self.skipped_duplicates = dup_c + dup_d
        self.skipped_unreadable = 0
        self._pair(color, depth, max_dt_s)

    @property
    def accel_samples(self) -> list[AccelSample]:
        """Accelerometer readings of the dump (read on first use; other sizes ignored)."""
        samples = []
        warned = False
        for e in self._accel_entries:
            try:
                data = e.path.read_bytes()
            except OSError:
                data = b""
            if len(data) != _TILT_STATE.size:
                if not warned:
                    log.warning("%s: accelerometer dump of %d bytes, expected %d; ignored",
                                e.path, len(data), _TILT_STATE.size)
                    warned = True
                continue
            x, y, z, tilt, status = _TILT_STATE.unpack(data)
            samples.append(AccelSample(e.t_s, (x, y, z), tilt / 2.0, status))
        return samples

    def read_raw(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Pair ``i``: (colour RGB uint8, unregistered raw disparity uint16)."""
        color, depth = self._pairs[i]
        return (read_ppm_rgb(color.path, self._intrinsics),
                read_pgm_raw(depth.path, self.calibration.depth))

    def read_frame(self, i: int) -> RGBDFrame:
        rgb, raw = self.read_raw(i)
        depth_m = register_depth_to_color(raw_to_meters(raw, self.calibration.disparity),
                                          self.calibration, self._intrinsics)
        return RGBDFrame(rgb, depth_m, self._pairs[i][0].t_s, i, self._intrinsics)


class FakenectWriter:
    """Writes a fakenect dump that libfreenect's fakenect and `FakenectSource` can play.

    ``write(frame)`` takes a registered RGBDFrame and stores its depth as the depth camera
    would have seen it (``unregister_depth_from_color`` + ``meters_to_raw``; resampling
    loses a few edge pixels and quantises to the disparity step). ``write_raw`` stores the
    device's own buffers unchanged (for the USB recorder). Every file and INDEX.txt line is
    flushed before returning. The calibration is saved as calibration.json so the dump
    replays with the same registration.

    Args:
        out_dir: created if missing; InputError if it already has an INDEX.txt, unless
            ``overwrite`` (which removes only the files this writer creates).
        calibration: the device calibration (default Kinect v1, Burrus).
    """

    def __init__(self, out_dir: str | Path, *, overwrite: bool = False,
                 calibration: DepthCalibration | None = None) -> None:
        self.out_dir = Path(out_dir)
        self.calibration = calibration or DepthCalibration()
        index = self.out_dir / "INDEX.txt"
        if index.exists() and not overwrite:
            raise InputError(f"{index}: already exists (a dump is there); choose another directory or pass overwrite")
        try:
            self.out_dir.mkdir(parents=True, exist_ok=True)
            if overwrite:
                for p in self.out_dir.iterdir():
                    if _NAME.match(p.name) or p.name in ("INDEX.txt",) + CALIBRATION_FILES:
                        p.unlink()
            self._index = open(index, "w", encoding="utf-8")
        except OSError as exc:
            raise InputError(f"{self.out_dir}: cannot create dump ({exc.strerror})") from None
        self._calibration_saved = False
        self._color_intrinsics: CameraIntrinsics | None = None
        self._last_t: float | None = None
        self.frames_written = 0

    def _save_calibration(self, color: CameraIntrinsics) -> None:
        if self._calibration_saved:
            return
        cal = DepthCalibration(depth=self.calibration.depth, color=color,
                               R_color_depth=self.calibration.R_color_depth,
                               t_color_depth_m=self.calibration.t_color_depth_m,
                               disparity=self.calibration.disparity)
        (self.out_dir / "calibration.json").write_text(json.dumps(cal.to_dict(), indent=2) + "\n")
        self._calibration_saved = True
        self._color_intrinsics = color

    def _dump(self, kind: str, t_s: float, device_timestamp: int, payload: bytes, header: bytes = b"") -> None:
        name = f"{kind}-{t_s:f}-{int(device_timestamp) & 0xFFFFFFFF}.{_EXT[kind]}"
        with open(self.out_dir / name, "wb") as f:
            f.write(header)
            f.write(payload)
        self._index.write(name + "\n")
        self._index.flush()

    def write_raw(self, rgb: np.ndarray, raw_u16: np.ndarray, t_s: float, *,
                  device_timestamp: int | None = None,
                  color_intrinsics: CameraIntrinsics | None = None) -> None:
        """Store one colour image and one raw 11-bit depth buffer (depth camera's view)."""
        if self._index.closed:
            raise InputError(f"{self.out_dir}: writer is closed")
        color = color_intrinsics or self._color_intrinsics or self.calibration.color
        rgb = np.asarray(rgb)
        raw = np.asarray(raw_u16)
        dh, dw = self.calibration.depth.height, self.calibration.depth.width
        if rgb.dtype != np.uint8 or rgb.shape != (color.height, color.width, 3):
            raise InputError(f"{self.out_dir}: colour must be ({color.height}, {color.width}, 3) uint8, got {rgb.shape} {rgb.dtype}")
        if raw.shape != (dh, dw) or not np.issubdtype(raw.dtype, np.integer):
            raise InputError(f"{self.out_dir}: raw depth must be ({dh}, {dw}) integers, got {raw.shape} {raw.dtype}")
        t_key = float(f"{t_s:f}")
        if self._last_t is not None and t_key <= self._last_t:
            raise InputError(f"{self.out_dir}: t={t_s:f} s is not after the previous frame (t={self._last_t:f} s)")
        if self._color_intrinsics is not None and color != self._color_intrinsics:
            raise InputError(f"{self.out_dir}: colour intrinsics changed mid-dump; a dump holds one camera")
        self._save_calibration(color)
        ts = self.frames_written if device_timestamp is None else device_timestamp
        depth_bytes = np.ascontiguousarray(raw, dtype="<u2").tobytes()
        self._dump("d", t_s, ts, depth_bytes, f"P5 {dw} {dh} 65535\n".encode())
        self._dump("r", t_s, ts, np.ascontiguousarray(rgb).tobytes(), f"P6 {color.width} {color.height} 255\n".encode())
        self._last_t = t_key
        self.frames_written += 1

    def write(self, frame: RGBDFrame, *, device_timestamp: int | None = None) -> None:
        """Store a registered frame (depth un-registered and quantised to raw disparity)."""
        depth_cam_m = unregister_depth_from_color(frame.depth_m, self.calibration, frame.intrinsics)
        raw = meters_to_raw(depth_cam_m, self.calibration.disparity)
        self.write_raw(frame.rgb, raw, frame.t_s, device_timestamp=device_timestamp,
                       color_intrinsics=frame.intrinsics)

    def write_accel(self, t_s: float, accel_counts: tuple[int, int, int], tilt_deg: float = 0.0,
                    status: int = 0, *, device_timestamp: int = 0) -> None:
        """Store one accelerometer reading as fakenect's a-*.dump (raw tilt-state struct)."""
        x, y, z = (int(c) for c in accel_counts)
        self._dump("a", t_s, device_timestamp, _TILT_STATE.pack(x, y, z, int(round(tilt_deg * 2)), int(status)))

    def close(self) -> None:
        if not self._index.closed:
            self._index.close()

    def __enter__(self) -> "FakenectWriter":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
