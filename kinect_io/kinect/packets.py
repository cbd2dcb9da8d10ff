"""Kinect v1 isochronous packet headers and per-stream frame reassembly (pure, bytes in)."""

from __future__ import annotations

import struct
from dataclasses import dataclass, field

# Packet layout (OpenKinect protocol notes; libfreenect src/cameras.c `struct pkt_hdr`):
#   0-1 magic 'RB', 2 pad, 3 flag, 4 unk, 5 sequence (u8, wraps), 6-7 unk, 8-11 u32 LE timestamp.
HEADER_SIZE = 12
MAGIC = b"RB"
_HEADER = struct.Struct("<2sBBBBBBI")

# Stream base flags; the packet's flag is base|1 (start of frame), base|2 (middle), base|5 (end).
DEPTH_FLAG = 0x70
VIDEO_FLAG = 0x80
SOF, MOF, EOF = 0x1, 0x2, 0x5

# Endpoints of the camera device (0x02AE / 0x02BF).
VIDEO_ENDPOINT = 0x81
DEPTH_ENDPOINT = 0x82


@dataclass(frozen=True)
class PacketHeader:
    """The 12-byte header of one isochronous packet."""

    flag: int
    seq: int
    timestamp: int

    @property
    def stream(self) -> int:
        """Stream base flag (DEPTH_FLAG or VIDEO_FLAG)."""
        return self.flag & 0xF0

    @property
    def kind(self) -> int:
        """SOF, MOF or EOF (low bits of the flag)."""
        return self.flag & 0x0F


class _Hdr:
    __slots__ = ("flag", "seq", "timestamp")

    def __init__(self, flag: int, seq: int, timestamp: int) -> None:
        self.flag, self.seq, self.timestamp = flag, seq, timestamp


_TS = struct.Struct("<I")


def parse_header(packet: bytes | memoryview) -> PacketHeader | None:
    """The packet's header, or None for a packet too short or without the 'RB' magic."""
    if len(packet) < HEADER_SIZE:
        return None
    magic, _pad, flag, _u1, seq, _u2, _u3, ts = _HEADER.unpack_from(packet, 0)
    if magic != MAGIC:
        return None
    return PacketHeader(flag=flag, seq=seq, timestamp=ts)


def make_packet(flag: int, seq: int, timestamp: int, payload: bytes) -> bytes:
    """Build one packet in the device's format (used by fakes and tests)."""
    return _HEADER.pack(MAGIC, 0, flag, 0, seq & 0xFF, 0, 0, timestamp & 0xFFFFFFFF) + bytes(payload)


@dataclass(frozen=True)
class StreamSpec:
    """Geometry of one stream mode: frame size and payload bytes per packet.

    Max iso packet sizes are 1760 bytes (depth) and 1920 (video), including the 12-byte header
    (libfreenect DEPTH_PKTSIZE / VIDEO_PKTSIZE), so payloads are 1748 and 1908 bytes.
    """

    name: str
    flag: int
    frame_bytes: int
    payload_bytes: int
    #: byte written where a lost packet's data would be (0xFF unpacks to depth 2047 = no reading).
    fill_byte: int = 0

    @property
    def packets_per_frame(self) -> int:
        return -(-self.frame_bytes // self.payload_bytes)

    @property
    def last_payload_bytes(self) -> int:
        return self.frame_bytes - (self.packets_per_frame - 1) * self.payload_bytes

    def expected_payload(self, pkt_num: int) -> int:
        return self.last_payload_bytes if pkt_num == self.packets_per_frame - 1 else self.payload_bytes


# 640x480 11-bit packed depth: 640*480*11/8 = 422,400 bytes in 242 packets.
DEPTH_11BIT = StreamSpec("depth_11bit", DEPTH_FLAG, 640 * 480 * 11 // 8, 1760 - HEADER_SIZE, fill_byte=0xFF)
# 640x480 Bayer: 307,200 bytes in 162 packets.
BAYER_640 = StreamSpec("bayer_640", VIDEO_FLAG, 640 * 480, 1920 - HEADER_SIZE, fill_byte=0)


@dataclass(frozen=True, eq=False)
class RawFrame:
    """One reassembled frame of a stream.

    Attributes:
        spec: the stream mode.
        data: exactly ``spec.frame_bytes`` bytes; lost packets' spans hold ``spec.fill_byte``.
        timestamp: device timestamp (u32 ticks) of the frame's last packet.
        packets_received / packets_lost: counts for this frame.
    """

    spec: StreamSpec
    data: bytes
    timestamp: int
    packets_received: int
    packets_lost: int

    @property
    def complete(self) -> bool:
        return self.packets_lost == 0


@dataclass
class StreamStats:
    """Running counters of one assembler (what a status panel or a log reports)."""

    packets: int = 0
    frames: int = 0
    frames_dropped: int = 0
    packets_lost: int = 0
    resyncs: int = 0
    bad_packets: int = 0
    short_packets: int = 0


@dataclass
class FrameAssembler:
    """Reassemble one stream's frames from its packets, in arrival order.

    Lost packets are never resent: a gap of up to ``max_lost_packets`` in the sequence is
    tolerated (the gap is filled with ``spec.fill_byte`` and counted); a larger gap, a flag that
    does not fit the position in the frame (e.g. reordered packets), or an oversized payload
    drops the frame in progress and waits for the next start-of-frame flag (resync).
    Frames with more than ``max_lost_per_frame`` lost packets are dropped, not delivered.
    Mirrors the policy of libfreenect's stream_process (src/cameras.c).
    """

    spec: StreamSpec
    max_lost_packets: int = 5
    max_lost_per_frame: int = 5
    stats: StreamStats = field(default_factory=StreamStats)

    def __post_init__(self) -> None:
        self._buf = bytearray(self.spec.frame_bytes)
        self._synced = False
        self._seq = 0
        self._pkt_num = 0
        self._got = 0
        self._lost = 0
        self._last_ts = 0

    def _resync(self) -> None:
        if self._synced:
            self.stats.resyncs += 1
            if self._got:
                self.stats.frames_dropped += 1
        self._synced = False

    def _fill(self, start_pkt: int, count: int) -> None:
        ps = self.spec.payload_bytes
        a = start_pkt * ps
        b = min(self.spec.frame_bytes, (start_pkt + count) * ps)
        if b > a:
            self._buf[a:b] = bytes([self.spec.fill_byte]) * (b - a)

    def _finish(self, timestamp: int) -> RawFrame | None:
        frame = None
        if self._lost <= self.max_lost_per_frame:
            frame = RawFrame(self.spec, bytes(self._buf), timestamp, self._got, self._lost)
            self.stats.frames += 1
        else:
            self.stats.frames_dropped += 1
        self._pkt_num = self._got = self._lost = 0
        return frame

    def feed(self, packet: bytes | memoryview) -> RawFrame | None:
        """Add one packet (header + payload); returns a frame when one completes."""
        # Hot path (~8,000 packets/s): unpack the header in place rather than via parse_header.
        if len(packet) < HEADER_SIZE or packet[0] != 0x52 or packet[1] != 0x42:  # b"RB"
            if len(packet):  # empty iso slots are normal between frames
                self.stats.bad_packets += 1
            return None
        if packet[3] & 0xF0 != self.spec.flag:
            return None
        hdr = _Hdr(packet[3], packet[5], _TS.unpack_from(packet, 8)[0])
        self.stats.packets += 1
        sof, mof, eof = self.spec.flag | SOF, self.spec.flag | MOF, self.spec.flag | EOF
        n = self.spec.packets_per_frame
        completed: RawFrame | None = None

        if not self._synced:
            if hdr.flag != sof:
                return None
            self._synced = True
            self._seq = hdr.seq
            self._pkt_num = self._got = self._lost = 0

        if hdr.seq != self._seq:
            lost = (hdr.seq - self._seq) & 0xFF  # the sequence byte wraps at 256
            self.stats.packets_lost += lost
            if lost > self.max_lost_packets:
                self._resync()
                return self._restart_if_sof(hdr, packet)
            left = n - self._pkt_num
            if left <= lost:
                # The frame's tail (including its end packet) was lost: deliver what we have.
                self._fill(self._pkt_num, left)
                self._lost += left
                completed = self._finish(self._last_ts)
                self._pkt_num = lost - left
                self._fill(0, self._pkt_num)
                self._lost = self._pkt_num
            else:
                self._fill(self._pkt_num, lost)
                self._pkt_num += lost
                self._lost += lost
            self._seq = hdr.seq

        pos = self._pkt_num
        expected_flag = sof if pos == 0 else eof if pos == n - 1 else mof
        if hdr.flag != expected_flag:
            self._resync()
            restarted = self._restart_if_sof(hdr, packet)
            return completed or restarted

        payload = memoryview(packet)[HEADER_SIZE:]
        expected = self.spec.expected_payload(pos)
        if len(payload) > expected:
            self.stats.bad_packets += 1
            self._resync()
            return completed
        start = pos * self.spec.payload_bytes
        self._buf[start:start + len(payload)] = payload
        if len(payload) < expected:
            # A truncated packet: keep its bytes, mark the rest as missing.
            self.stats.short_packets += 1
            gap_a, gap_b = start + len(payload), start + expected
            self._buf[gap_a:gap_b] = bytes([self.spec.fill_byte]) * (gap_b - gap_a)
        self._pkt_num += 1
        self._seq = (self._seq + 1) & 0xFF
        self._got += 1
        self._last_ts = hdr.timestamp
        if hdr.flag == eof:
            frame = self._finish(hdr.timestamp)
            return completed or frame
        return completed

    def _restart_if_sof(self, hdr, packet: bytes | memoryview) -> RawFrame | None:
        # The packet that broke sync may itself start the next frame: don't waste it.
        if hdr.flag == (self.spec.flag | SOF):
            self.stats.packets -= 1
            return self.feed(packet)
        return None



def frame_to_packets(spec: StreamSpec, data: bytes, *, seq0: int = 0, timestamp: int = 0) -> list[bytes]:
    """Split one frame's bytes into packets as the device sends them (for fakes and tests)."""
    if len(data) != spec.frame_bytes:
        raise ValueError(f"{spec.name}: frame must be {spec.frame_bytes} bytes, got {len(data)}")
    out = []
    n = spec.packets_per_frame
    for i in range(n):
        kind = SOF if i == 0 else EOF if i == n - 1 else MOF
        chunk = data[i * spec.payload_bytes:(i + 1) * spec.payload_bytes]
        out.append(make_packet(spec.flag | kind, seq0 + i, timestamp, chunk))
    return out
