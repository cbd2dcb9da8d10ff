"""Asynchronous isochronous streaming from the camera (python-libusb1), many transfers in flight.

pyusb 1.3.1 runs one blocking iso transfer at a time and drops per-packet lengths; the camera
sends ~8,000 packets/s on two endpoints, and a lost packet is never resent. So the stream uses
libusb's asynchronous API through `usb1`: N transfers of P packets each stay submitted per
endpoint, and every completed transfer is resubmitted from its callback.

The camera is opened once, here: on Linux only one handle may claim interface 0, and the iso
endpoints belong to it, so the same usb1 handle also carries the GM/RB command channel
(`Usb1Control`). pyusb finds the device and detaches gspca_kinect before this handle is opened.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Iterable, Protocol

from kinect_io.errors import DeviceNotAvailable
from kinect_io.kinect.packets import DEPTH_ENDPOINT, VIDEO_ENDPOINT
from kinect_io.usb import errors as usb_errors

Packet = tuple[int, bytes]  # (endpoint, header + payload)


class IsoPacketSource(Protocol):
    """The one seam between USB and the pure parsers: packets in arrival order."""

    def poll(self, timeout_s: float) -> list[Packet]:
        """Packets that arrived within ``timeout_s`` (maybe none). Raises SensorLost when gone."""

    def close(self) -> None: ...


class SensorLost(DeviceNotAvailable):
    """The device stopped answering (unplugged, reset, or powered off)."""


@dataclass(frozen=True)
class IsoConfig:
    """Transfer geometry. libfreenect uses 16 x 16 on Linux (src/usb_libusb10.h); Python's pauses
    (GIL, GC) are longer than C's, so the default keeps ~64 ms of packets in flight per endpoint
    (at 8,000 microframes/s), within libfreenect's rule transfers x packets <= 1000."""

    transfers: int = 32
    packets_per_transfer: int = 16
    # Per-packet buffer sizes when the endpoint's max iso packet size can't be read. Depth
    # packets carry at most 1760 bytes, but libfreenect sizes both buffers 1920
    # (DEPTH_PKTBUF/VIDEO_PKTBUF): a buffer smaller than what the endpoint may send overflows.
    depth_packet_bytes: int = 1920
    video_packet_bytes: int = 1920


class Usb1Control:
    """ControlChannel (kinect_io.usb.camera) over a usb1 device handle."""

    def __init__(self, handle) -> None:
        self.handle = handle

    def control_out(self, request_type, request, value, index, data, timeout_ms):
        return self.handle.controlWrite(request_type, request, value, index, bytes(data), timeout_ms)

    def control_in(self, request_type, request, value, index, length, timeout_ms):
        return bytes(self.handle.controlRead(request_type, request, value, index, length, timeout_ms))


@dataclass
class Usb1IsoPacketSource:
    """IsoPacketSource over a claimed usb1 handle of the camera."""

    context: object
    handle: object
    endpoints: tuple[int, ...] = (DEPTH_ENDPOINT, VIDEO_ENDPOINT)
    config: IsoConfig = field(default_factory=IsoConfig)

    def __post_init__(self) -> None:
        usb1 = _usb1()
        self._usb1 = usb1
        self._pending: list[Packet] = []
        self._transfers = []
        self._lost_reason: str | None = None
        self._closing = False
        for ep in self.endpoints:
            size = self._packet_size(ep)
            for _ in range(self.config.transfers):
                t = self.handle.getTransfer(iso_packets=self.config.packets_per_transfer)
                t.setIsochronous(ep, size * self.config.packets_per_transfer, callback=self._on_done,
                                 user_data=ep)
                self._transfers.append(t)
        for t in self._transfers:
            t.submit()

    def _packet_size(self, ep: int) -> int:
        default = self.config.depth_packet_bytes if ep == DEPTH_ENDPOINT else self.config.video_packet_bytes
        try:
            size = self.handle.getDevice().getMaxISOPacketSize(ep)
        except Exception:  # noqa: BLE001 - fall back to the documented size (as libfreenect does)
            size = 0
        return size if size > 0 else default

    def _on_done(self, transfer) -> None:
        usb1 = self._usb1
        status = transfer.getStatus()
        ep = transfer.getUserData()
        if status == usb1.TRANSFER_COMPLETED:
            for pkt_status, buf in transfer.iterISO():
                if pkt_status == usb1.TRANSFER_COMPLETED and len(buf):
                    self._pending.append((ep, bytes(buf)))
        elif status == usb1.TRANSFER_NO_DEVICE:
            self._lost_reason = "Kinect unplugged (USB device gone)"
            return
        elif status == usb1.TRANSFER_CANCELLED:
            if not self._closing:  # on some platforms an unplug shows up as a cancel
                self._lost_reason = "Kinect transfers cancelled by the system (unplugged?)"
            return
        # Completed or a transient error: resubmit, as libfreenect does, or the stream dies out.
        if not self._closing:
            try:
                transfer.submit()
            except usb1.USBErrorNoDevice:
                self._lost_reason = "Kinect unplugged (resubmit failed: no device)"
            except usb1.USBError as exc:
                self._lost_reason = f"Kinect stream stopped ({exc})"

    def poll(self, timeout_s: float) -> list[Packet]:
        usb1 = self._usb1
        deadline = time.monotonic() + max(0.0, timeout_s)
        while not self._pending and self._lost_reason is None:
            left = deadline - time.monotonic()
            if left <= 0:
                break
            try:
                self.context.handleEventsTimeout(tv=min(left, 0.05))
            except usb1.USBErrorInterrupted:
                continue
            except usb1.USBError as exc:
                self._lost_reason = f"Kinect event handling failed ({exc})"
        if self._lost_reason is not None and not self._pending:
            raise SensorLost(self._lost_reason)
        out, self._pending = self._pending, []
        return out

    def close(self) -> None:
        self._closing = True
        for t in self._transfers:
            try:
                if t.isSubmitted():
                    t.cancel()
            except Exception:  # noqa: BLE001 - device may already be gone
                pass
        deadline = time.monotonic() + 1.0
        while any(_submitted(t) for t in self._transfers) and time.monotonic() < deadline:
            try:
                self.context.handleEventsTimeout(tv=0.05)
            except Exception:  # noqa: BLE001
                break
        self._transfers = []


def _submitted(t) -> bool:
    try:
        return t.isSubmitted()
    except Exception:  # noqa: BLE001
        return False


def _usb1():
    from kinect_io.usb._libusb import import_usb1

    return import_usb1()


@dataclass
class Usb1Camera:
    """The camera opened with usb1: context, claimed handle, and its control channel."""

    context: object
    handle: object
    what: str

    @property
    def control(self) -> Usb1Control:
        return Usb1Control(self.handle)

    def iso_source(self, config: IsoConfig | None = None) -> Usb1IsoPacketSource:
        return Usb1IsoPacketSource(self.context, self.handle, config=config or IsoConfig())

    def close(self) -> None:
        for step in (lambda: self.handle.releaseInterface(0), self.handle.close, self.context.close):
            try:
                step()
            except Exception:  # noqa: BLE001 - teardown of a possibly vanished device
                pass


def open_camera_usb1(bus: int, address: int, *, k4w: bool, what: str) -> Usb1Camera:
    """Open and claim the camera at (bus, address); K4W needs interface 0 alt setting 1."""
    usb1 = _usb1()
    ctx = usb1.USBContext()
    ctx.open()
    try:
        dev = next((d for d in ctx.getDeviceIterator(skip_on_error=True)
                    if d.getBusNumber() == bus and d.getDeviceAddress() == address), None)
        if dev is None:
            raise DeviceNotAvailable(f"{what}: vanished between discovery and open; plug it back in")
        handle = dev.open()
        try:
            if handle.kernelDriverActive(0):
                handle.detachKernelDriver(0)
        except (usb1.USBErrorNotSupported, NotImplementedError):
            pass
        handle.claimInterface(0)
        if k4w:
            handle.setInterfaceAltSetting(0, 1)
        return Usb1Camera(ctx, handle, what)
    except usb1.USBError as exc:
        ctx.close()
        raise usb_errors.device_error(what, exc) from None
    except BaseException:
        ctx.close()
        raise


def iter_packets(source: IsoPacketSource, timeout_s: float = 0.1) -> Iterable[Packet]:
    """Packets from ``source`` forever (until SensorLost)."""
    while True:
        yield from source.poll(timeout_s)
