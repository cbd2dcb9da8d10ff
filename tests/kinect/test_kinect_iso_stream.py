"""The usb1 async iso path against a stand-in for python-libusb1's transfer objects."""

import collections

import pytest

from kinect_io.kinect.packets import BAYER_640, DEPTH_11BIT, FrameAssembler, frame_to_packets
from kinect_io.usb._libusb import import_usb1
from kinect_io.usb.iso_stream import IsoConfig, SensorLost, Usb1Control, Usb1IsoPacketSource

usb1 = import_usb1()


class FakeTransfer:
    """Mimics usb1.USBTransfer's iso calls: setIsochronous, submit, getStatus, iterISO, cancel."""

    def __init__(self, ctx, n):
        self.ctx, self.n, self.submitted, self.status = ctx, n, False, None
        self.results = []

    def setIsochronous(self, ep, length, callback=None, user_data=None):
        self.ep, self.length, self.callback, self.user_data = ep, length, callback, user_data

    def submit(self):
        if self.ctx.gone:
            raise usb1.USBErrorNoDevice()
        self.submitted = True
        self.ctx.queue.append(self)

    def isSubmitted(self):
        return self.submitted

    def cancel(self):
        self.status_on_next = usb1.TRANSFER_CANCELLED

    def getStatus(self):
        return self.status

    def getUserData(self):
        return self.user_data

    def iterISO(self):
        return iter(self.results)


class FakeContext:
    def __init__(self, packets_by_ep):
        self.queue = collections.deque()
        self.data = {ep: collections.deque(p) for ep, p in packets_by_ep.items()}
        self.gone = False
        self.submits = 0

    def handleEventsTimeout(self, tv=0):
        for _ in range(len(self.queue)):
            t = self.queue.popleft()
            t.submitted = False
            if getattr(t, "status_on_next", None) is not None:
                t.status = t.status_on_next
            elif self.gone:
                t.status = usb1.TRANSFER_NO_DEVICE
            else:
                t.status = usb1.TRANSFER_COMPLETED
                d = self.data[t.ep]
                # an iso slot can be empty (nothing sent in that microframe): length 0
                t.results = [(usb1.TRANSFER_COMPLETED, d.popleft() if d else b"") for _ in range(t.n)]
            t.callback(t)


class FakeHandle:
    def __init__(self, ctx):
        self.ctx = ctx

    def getTransfer(self, iso_packets=0):
        return FakeTransfer(self.ctx, iso_packets)

    def getDevice(self):
        class D:
            def getMaxISOPacketSize(self, ep):
                return {0x81: 1920, 0x82: 1760}[ep]
        return D()


def test_many_transfers_in_flight_and_per_packet_lengths():
    f_depth = bytes(range(256)) * (DEPTH_11BIT.frame_bytes // 256)
    f_video = bytes(BAYER_640.frame_bytes)
    ctx = FakeContext({0x82: frame_to_packets(DEPTH_11BIT, f_depth), 0x81: frame_to_packets(BAYER_640, f_video)})
    src = Usb1IsoPacketSource(ctx, FakeHandle(ctx), config=IsoConfig(transfers=4, packets_per_transfer=8))
    assert len(ctx.queue) == 8  # 4 transfers per endpoint submitted up front
    assert {t.length for t in src._transfers} == {8 * 1760, 8 * 1920}  # sized from wMaxPacketSize
    asm = {0x82: FrameAssembler(DEPTH_11BIT), 0x81: FrameAssembler(BAYER_640)}
    frames = []
    for _ in range(40):
        for ep, pkt in src.poll(0.01):
            f = asm[ep].feed(pkt)
            if f is not None:
                frames.append((ep, f.data))
        if len(frames) == 2:
            break
    assert sorted(ep for ep, _ in frames) == [0x81, 0x82]
    assert dict(frames)[0x82] == f_depth and dict(frames)[0x81] == f_video
    assert len(ctx.queue) == 8  # every completed transfer was resubmitted
    src.close()


def test_unplug_raises_sensor_lost():
    ctx = FakeContext({0x82: [], 0x81: []})
    src = Usb1IsoPacketSource(ctx, FakeHandle(ctx), config=IsoConfig(transfers=2, packets_per_transfer=8))
    assert src.poll(0.01) == []
    ctx.gone = True
    with pytest.raises(SensorLost, match="unplugged"):
        src.poll(0.05)


def test_usb1_control_adapter_calls_control_read_write():
    calls = []

    class H:
        def controlWrite(self, *a):
            calls.append(("w",) + a)
            return len(a[4])

        def controlRead(self, *a):
            calls.append(("r",) + a)
            return b"RB\x00\x00"
    c = Usb1Control(H())
    assert c.control_out(0x40, 0, 0, 0, b"GM12", 500) == 4
    assert c.control_in(0xC0, 0, 0, 0, 0x200, 500) == b"RB\x00\x00"
    assert calls[1] == ("r", 0xC0, 0, 0, 0, 0x200, 500)
