"""Upload the audio firmware to a 1473 / K4W Kinect so its tilt, LED and accelerometer work."""

from __future__ import annotations

import os
import struct
import time
from dataclasses import dataclass
from pathlib import Path

from kinect_io.errors import DeviceNotAvailable
from kinect_io.usb import errors as usb_errors

FIRMWARE_NAME = "audios.bin"
ENV_VAR = "KINECT_AUDIO_FIRMWARE"
# The same places libfreenect looks (src/loader.c), so a machine set up for it works here too.
SEARCH_DIRS = ("$LIBFREENECT_FIRMWARE_PATH", ".", "~/.libfreenect", "/usr/local/share/libfreenect",
               "/usr/share/libfreenect")
MISSING_HINT = (f"the 1473/K4W Kinect needs Microsoft's audio firmware '{FIRMWARE_NAME}' for tilt/LED/"
                f"accelerometer (not shipped here: it is not redistributable); get it with libfreenect's "
                f"src/fwfetcher.py and set {ENV_VAR}=/path/to/{FIRMWARE_NAME} or copy it to ~/.libfreenect/")

_BOOT_CMD = struct.Struct("<6I")  # magic, tag, bytes, cmd, addr, unk (libfreenect loader.h)
_FW_HEADER = struct.Struct("<IHHHHIII")  # magic, ver minor/major/release/patch, base, size, entry
BOOT_MAGIC = 0x06022009
REPLY_MAGIC = 0x0A6FE000
CMD_WRITE_PAGE = 0x03
CMD_JUMP = 0x04
PAGE_BYTES = 0x4000
CHUNK_BYTES = 512


@dataclass(frozen=True)
class FirmwareImage:
    magic: int
    version: str
    base_addr: int
    entry_addr: int
    body: bytes


def parse_firmware(data: bytes, origin: str = FIRMWARE_NAME) -> FirmwareImage:
    """Parse the image header; DeviceNotAvailable naming ``origin`` when the file is not an audio firmware."""
    if len(data) < _FW_HEADER.size:
        raise DeviceNotAvailable(f"{origin}: too small to be a Kinect audio firmware ({len(data)} bytes)")
    magic, vmin, vmaj, vrel, vpatch, base, size, entry = _FW_HEADER.unpack_from(data)
    if size > len(data):
        raise DeviceNotAvailable(f"{origin}: header declares {size} bytes but the file has {len(data)}")
    return FirmwareImage(magic, f"{vmaj}.{vmin}.{vrel}.{vpatch}", base, entry, data[:size])


def find_firmware(explicit: str | os.PathLike | None = None) -> Path | None:
    """The firmware file: ``explicit``, $KINECT_AUDIO_FIRMWARE, or libfreenect's search path."""
    if explicit:
        p = Path(explicit).expanduser()
        if not p.is_file():
            raise DeviceNotAvailable(f"{p}: audio firmware file not found; {MISSING_HINT}")
        return p
    env = os.environ.get(ENV_VAR)
    if env:
        p = Path(env).expanduser()
        if not p.is_file():
            raise DeviceNotAvailable(f"{ENV_VAR}={env}: no such file; {MISSING_HINT}")
        return p
    for d in SEARCH_DIRS:
        d = os.path.expandvars(d)
        if d.startswith("$"):
            continue
        p = Path(d).expanduser() / FIRMWARE_NAME
        if p.is_file():
            return p
    return None


def needs_firmware(audio_dev) -> bool:
    """True while the audio device runs its boot loader (one interface; firmware adds a second)."""
    try:
        return audio_dev.get_active_configuration().bNumInterfaces < 2
    except Exception:  # noqa: BLE001 - unconfigured: boot loader state
        return True


def upload(audio_dev, image: FirmwareImage, *, timeout_ms: int = 1000) -> None:
    """Write the image page by page, then jump to its entry point; the device re-enumerates."""
    import usb.core

    tag = 0

    def reply() -> None:
        status = bytes(audio_dev.read(0x81, 512, timeout_ms))
        if len(status) != 12 or struct.unpack_from("<I", status)[0] != REPLY_MAGIC:
            raise DeviceNotAvailable("Kinect audio device: unexpected reply during firmware upload; re-plug it")

    try:
        addr = image.base_addr
        for off in range(0, len(image.body), PAGE_BYTES):
            page = image.body[off:off + PAGE_BYTES]
            audio_dev.write(0x01, _BOOT_CMD.pack(BOOT_MAGIC, tag, len(page), CMD_WRITE_PAGE, addr, 0), timeout_ms)
            for c in range(0, len(page), CHUNK_BYTES):
                audio_dev.write(0x01, page[c:c + CHUNK_BYTES], timeout_ms)
            reply()
            addr += len(page)
            tag += 1
        audio_dev.write(0x01, _BOOT_CMD.pack(BOOT_MAGIC, tag, 0, CMD_JUMP, image.entry_addr, 0), timeout_ms)
    except usb.core.USBError as exc:
        raise usb_errors.device_error("Kinect audio device (firmware upload)", exc) from None
    try:
        reply()  # the device may already be re-enumerating (libfreenect ignores this reply too)
    except (usb.core.USBError, DeviceNotAvailable):
        pass


def wait_for_reenumeration(find_audio, serial: str | None, *, timeout_s: float = 10.0, poll_s: float = 1.0):
    """Poll ``find_audio()`` (-> list of audio devices) until one with ``serial`` runs the firmware."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for dev in find_audio():
            try:
                same = serial is None or dev.serial_number == serial
            except Exception:  # noqa: BLE001 - mid re-enumeration
                continue
            if same and not needs_firmware(dev):
                return dev
        time.sleep(poll_s)
    raise DeviceNotAvailable(f"Kinect audio device did not come back within {timeout_s:.0f} s after the "
                             f"firmware upload; re-plug the Kinect")
