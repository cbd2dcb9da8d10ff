"""A simulated Kinect v1 behind a fake pyusb backend and a fake IsoPacketSource.

It speaks the documented protocol — GM/RB camera commands, 1414 motor control requests,
1473 audio-device bulk commands and firmware boot loader — so the real device code runs
against it unchanged: tests use it, and `kinect:fake` opens it as a source for trying the
console's device panel without hardware. It is a model of the protocol notes, not a capture of
a real device: anything the notes do not say (timing, undocumented replies) is a guess.
"""

from __future__ import annotations

import errno
import struct
import threading
from dataclasses import dataclass, field
from types import SimpleNamespace

import usb.backend
import usb.core

from kinect_io.kinect import calibration as cal
from kinect_io.kinect.tilt import COUNTS_PER_G, make_motor_state
from kinect_io.usb import camera as cam_proto
from kinect_io.usb import discovery as ids
from kinect_io.usb import firmware as fw
from kinect_io.usb import motor as motor_proto


def _usb_error(code: int, text: str) -> usb.core.USBError:
    libusb_code = {errno.EACCES: -3, errno.EBUSY: -6, errno.ENODEV: -4, errno.ETIMEDOUT: -7}.get(code, -1)
    return usb.core.USBError(text, libusb_code, code)


def _ep(addr: int, attrs: int, size: int):
    return SimpleNamespace(bLength=7, bDescriptorType=5, bEndpointAddress=addr, bmAttributes=attrs,
                           wMaxPacketSize=size, bInterval=1, bRefresh=0, bSynchAddress=0, extra_descriptors=[])


@dataclass
class FakeUsbDevice:
    """One USB device of the simulated Kinect (descriptor + configuration)."""

    id_product: int
    bcd_device: int
    address: int
    port_numbers: tuple[int, ...]
    interfaces: list[list]  # per interface: list of endpoint descriptors
    serial: str = "A00366A08793039A"
    bus: int = 1
    kernel_driver: bool = False

    def descriptor(self):
        return SimpleNamespace(
            bLength=18, bDescriptorType=1, bcdUSB=0x0200, bDeviceClass=0, bDeviceSubClass=0,
            bDeviceProtocol=0, bMaxPacketSize0=64, idVendor=ids.VID_MICROSOFT, idProduct=self.id_product,
            bcdDevice=self.bcd_device, iManufacturer=1, iProduct=2, iSerialNumber=3, bNumConfigurations=1,
            address=self.address, bus=self.bus, port_number=self.port_numbers[-1],
            port_numbers=self.port_numbers, speed=3)


@dataclass
class FakeKinectHardware:
    """State of one simulated Kinect: registers, motor, audio firmware, plugged in or not."""

    model: ids.KinectModel = ids.KinectModel.K1414
    tilt_deg: float = 0.0
    led: int = 0
    accel_counts: tuple[int, int, int] = (0, int(COUNTS_PER_G), 0)
    firmware_loaded: bool = False
    accel_follows_tilt: bool = False  # gravity seen by the accelerometer turns with the motor
    plugged: bool = True
    open_errno: int | None = None  # e.g. errno.EACCES to simulate a missing udev rule
    claim_errno: int | None = None  # e.g. errno.EBUSY
    kernel_driver_on_camera: bool = True
    detach_errno: int | None = None
    empty_polls: int = 1  # reply polls answered with nothing before the reply (as real cameras do)
    registers: dict[int, int] = field(default_factory=dict)
    register_writes: list[tuple[int, int]] = field(default_factory=list)
    commands: list[int] = field(default_factory=list)
    motor_requests: list[tuple[int, int]] = field(default_factory=list)
    audio_commands: list[int] = field(default_factory=list)
    firmware_bytes: bytearray = field(default_factory=bytearray)
    generation: int = 0  # bumps at every (re)plug, so addresses change like a real re-enumeration

    def __post_init__(self) -> None:
        self._lock = threading.RLock()
        self._reply: bytes | None = None
        self._polls = 0
        self._audio_replies: list[bytes] = []
        self._boot_expect = 0
        self._reenumerate_after_reply = False

    def _tilted(self, deg: float) -> None:
        self.tilt_deg = deg
        if self.accel_follows_tilt:
            import math

            r = math.radians(deg)
            self.accel_counts = (0, int(round(COUNTS_PER_G * math.cos(r))), int(round(COUNTS_PER_G * math.sin(r))))

    # -- topology ---------------------------------------------------------------------------
    def devices(self) -> list[FakeUsbDevice]:
        if not self.plugged:
            return []
        base = 10 + 4 * self.generation
        iso = [_ep(0x81, 0x01, 1920), _ep(0x82, 0x01, 1760)]
        bulk = [_ep(0x01, 0x02, 512), _ep(0x81, 0x02, 512)]
        audio_ifaces = [bulk, []] if (self.firmware_loaded or self.model is ids.KinectModel.K1414) else [bulk]
        cam_pid = ids.PID_K4W_CAMERA if self.model is ids.KinectModel.K4W else ids.PID_CAMERA
        bcd = ids.BCD_DEVICE_1414 if self.model is ids.KinectModel.K1414 else 0x010F
        devs = [FakeUsbDevice(cam_pid, bcd, base + 1, (2, 1), [iso], kernel_driver=self.kernel_driver_on_camera),
                FakeUsbDevice(ids.PID_AUDIO if self.model is not ids.KinectModel.K4W else ids.PID_K4W_AUDIO[0],
                              0x010F, base + 2, (2, 2), audio_ifaces)]
        if self.model is ids.KinectModel.K1414:
            devs.append(FakeUsbDevice(ids.PID_MOTOR, 0x010B, base + 3, (2, 3), [[]]))
        else:
            devs.append(FakeUsbDevice(ids.PID_1473_HUB_DEVICE, 0x010F, base + 3, (2, 3), [[]]))
        return devs

    def unplug(self) -> None:
        with self._lock:
            self.plugged = False

    def replug(self) -> None:
        with self._lock:
            self.plugged = True
            self.generation += 1
            self.registers.clear()
            self.firmware_loaded = False  # firmware lives in RAM

    @property
    def depth_streaming(self) -> bool:
        return self.plugged and self.registers.get(cam_proto.REG_DEPTH_STREAM) == 2

    @property
    def video_streaming(self) -> bool:
        return self.plugged and self.registers.get(cam_proto.REG_VIDEO_STREAM) == 1

    # -- camera command channel ---------------------------------------------------------------
    def camera_out(self, data: bytes) -> int:
        magic, words, opcode, tag = struct.unpack_from("<2sHHH", data)
        payload = data[8:]
        if magic != cam_proto.REQUEST_MAGIC or words * 2 != len(payload):
            self._reply = b"XX" + bytes(6)
            return len(data)
        self.commands.append(opcode)
        body = self._camera_reply_body(opcode, payload)
        self._reply = struct.pack("<2sHHH", cam_proto.REPLY_MAGIC, len(body) // 2, opcode, tag) + body
        self._polls = 0
        return len(data)

    def _camera_reply_body(self, opcode: int, payload: bytes) -> bytes:
        if opcode == cam_proto.OPCODE_WRITE_REGISTER:
            reg, value = struct.unpack("<HH", payload)
            self.registers[reg] = value
            self.register_writes.append((reg, value))
            return b"\x00\x00"
        if opcode == cam_proto.OPCODE_READ_REGISTER:
            (reg,) = struct.unpack("<H", payload)
            return struct.pack("<HH", reg, self.registers.get(reg, 0))
        if opcode == cam_proto.OPCODE_ALGORITHM_PARAMS:
            param = struct.unpack_from("<H", payload)[0]
            if param == cam_proto.PARAM_PAD_INFO:
                return struct.pack("<H3H", 0, 0, 0, 0)
            if param == cam_proto.PARAM_CONST_SHIFT:
                return struct.pack("<HH", 0, 200)
            if param == cam_proto.PARAM_REGISTRATION:
                values = [i * 100 for i in range(len(cal.REG_INFO_FIELDS))]
                return b"\x00\x00" + struct.pack(f"<{len(values)}i", *values)
        if opcode == cam_proto.OPCODE_GET_FIXED_PARAMS:
            n = cal.ZERO_PLANE_REPLY_BYTES["1414" if self.model is ids.KinectModel.K1414 else "other"]
            body = bytearray(n)
            struct.pack_into("<4f", body, cal.ZERO_PLANE_OFFSET, 7.5, 2.3, 120.0, 0.1042)
            return bytes(body)
        return b""

    def camera_in(self, length: int) -> bytes:
        if self._reply is None or self._polls < self.empty_polls:
            self._polls += 1
            return b""
        reply, self._reply = self._reply, None
        return reply[:length]

    # -- 1414 motor -----------------------------------------------------------------------------
    def motor_control(self, request_type: int, request: int, value: int, length: int) -> bytes:
        self.motor_requests.append((request, value))
        if request_type == 0x40 and request == motor_proto.REQ_SET_TILT:
            self._tilted(struct.unpack("<h", struct.pack("<H", value))[0] / 2.0)
            return b""
        if request_type == 0x40 and request == motor_proto.REQ_SET_LED:
            self.led = value
            return b""
        if request_type == 0xC0 and request == motor_proto.REQ_GET_STATE:
            return make_motor_state(self.accel_counts, self.tilt_deg, 0)[:length]
        raise _usb_error(errno.EPIPE, "Pipe error")

    # -- 1473 / K4W audio device ---------------------------------------------------------------
    def audio_write(self, data: bytes) -> int:
        if self._boot_expect:  # firmware page data
            self.firmware_bytes += data
            self._boot_expect -= len(data)
            if self._boot_expect <= 0:
                self._boot_expect = 0
                self._audio_replies.append(struct.pack("<3I", fw.REPLY_MAGIC, 0, 0))
            return len(data)
        magic, tag, arg1, cmd = struct.unpack_from("<4I", data)
        if magic != motor_proto.AUDIO_CMD_MAGIC:
            self._audio_replies.append(struct.pack("<3I", 0xDEADBEEF, tag, 1))
            return len(data)
        self.audio_commands.append(cmd)
        if not self.firmware_loaded:  # boot loader: write page (0x03) / jump (0x04)
            if cmd == fw.CMD_WRITE_PAGE:
                self._boot_expect = arg1
            elif cmd == fw.CMD_JUMP:
                self._audio_replies.append(struct.pack("<3I", fw.REPLY_MAGIC, tag, 0))
                self._reenumerate_after_reply = True
            return len(data)
        arg2 = struct.unpack_from("<i", data, 16)[0] if len(data) >= 20 else None
        if cmd == motor_proto.AUDIO_CMD_TILT:
            self._tilted(float(arg2))
        elif cmd == motor_proto.AUDIO_CMD_LED:
            self.led = arg2
        elif cmd == motor_proto.AUDIO_CMD_STATE:
            state = bytearray(0x68)
            struct.pack_into("<4i", state, 16, *self.accel_counts, int(self.tilt_deg))
            self._audio_replies.append(bytes(state))
        self._audio_replies.append(struct.pack("<3I", motor_proto.AUDIO_REPLY_MAGIC, tag, 0))
        return len(data)

    def audio_read(self, length: int) -> bytes:
        if not self._audio_replies:
            raise _usb_error(errno.ETIMEDOUT, "Operation timed out")
        reply = self._audio_replies.pop(0)[:length]
        if self._reenumerate_after_reply and not self._audio_replies:
            # The firmware runs: the device drops off and comes back with a second interface.
            self._reenumerate_after_reply = False
            self.firmware_loaded = True
            self.generation += 1
        return reply


class FakeBackend(usb.backend.IBackend):
    """A pyusb backend whose bus holds one FakeKinectHardware."""

    def __init__(self, hw: FakeKinectHardware) -> None:
        self.hw = hw
        self._claimed: dict[int, set] = {}

    def _dev(self, handle) -> FakeUsbDevice:
        with self.hw._lock:
            live = {(d.address, d.id_product) for d in self.hw.devices()}
        if (handle.address, handle.id_product) not in live:
            raise _usb_error(errno.ENODEV, "No such device (it may have been disconnected)")
        return handle

    def enumerate_devices(self):
        return list(self.hw.devices())

    def get_parent(self, dev):
        return None

    def get_device_descriptor(self, dev):
        return dev.descriptor()

    def get_configuration_descriptor(self, dev, config):
        return SimpleNamespace(bLength=9, bDescriptorType=2, wTotalLength=64, bNumInterfaces=len(dev.interfaces),
                               bConfigurationValue=1, iConfiguration=0, bmAttributes=0x80, bMaxPower=250,
                               extra_descriptors=[])

    def get_interface_descriptor(self, dev, intf, alt, config):
        if intf >= len(dev.interfaces):
            raise IndexError("no such interface")
        return SimpleNamespace(bLength=9, bDescriptorType=4, bInterfaceNumber=intf, bAlternateSetting=alt,
                               bNumEndpoints=len(dev.interfaces[intf]), bInterfaceClass=0xFF,
                               bInterfaceSubClass=0xFF, bInterfaceProtocol=0xFF, iInterface=0,
                               extra_descriptors=[])

    def get_endpoint_descriptor(self, dev, ep, intf, alt, config):
        return dev.interfaces[intf][ep]

    def open_device(self, dev):
        if self.hw.open_errno is not None:
            raise _usb_error(self.hw.open_errno, "Access denied (insufficient permissions)")
        return self._dev(dev)

    def close_device(self, dev_handle):
        self._claimed.pop(id(dev_handle), None)

    def set_configuration(self, dev_handle, config_value):
        self._dev(dev_handle)

    def get_configuration(self, dev_handle):
        self._dev(dev_handle)
        return 1

    def set_interface_altsetting(self, dev_handle, intf, altsetting):
        self._dev(dev_handle)

    def claim_interface(self, dev_handle, intf):
        self._dev(dev_handle)
        if self.hw.claim_errno is not None:
            raise _usb_error(self.hw.claim_errno, "Resource busy")

    def release_interface(self, dev_handle, intf):
        pass

    def is_kernel_driver_active(self, dev_handle, intf):
        return self._dev(dev_handle).id_product in (ids.PID_CAMERA, ids.PID_K4W_CAMERA) and \
            self.hw.kernel_driver_on_camera

    def detach_kernel_driver(self, dev_handle, intf):
        if self.hw.detach_errno is not None:
            raise _usb_error(self.hw.detach_errno, "Resource busy")
        self.hw.kernel_driver_on_camera = False

    def attach_kernel_driver(self, dev_handle, intf):
        self.hw.kernel_driver_on_camera = True

    def ctrl_transfer(self, dev_handle, bmRequestType, bRequest, wValue, wIndex, data, timeout):
        dev = self._dev(dev_handle)
        if bmRequestType == 0x80 and bRequest == 0x06 and (wValue >> 8) == 3:  # GET_DESCRIPTOR(string)
            text = dev.serial if (wValue & 0xFF) else None
            reply = b"\x04\x03\x09\x04" if text is None else bytes([2 + 2 * len(text), 3]) + text.encode("utf-16-le")
            reply = reply[:len(data)]
            data[:len(reply)] = type(data)(data.typecode, reply)
            return len(reply)
        with self.hw._lock:
            if dev.id_product in (ids.PID_CAMERA, ids.PID_K4W_CAMERA):
                if bmRequestType & 0x80:
                    reply = self.hw.camera_in(len(data))
                    data[:len(reply)] = type(data)(data.typecode, reply)
                    return len(reply)
                return self.hw.camera_out(bytes(data))
            if dev.id_product == ids.PID_MOTOR:
                reply = self.hw.motor_control(bmRequestType, bRequest, wValue, len(data))
                if bmRequestType & 0x80:
                    data[:len(reply)] = type(data)(data.typecode, reply)
                    return len(reply)
                return len(data)
        raise _usb_error(errno.EPIPE, "Pipe error")

    def bulk_write(self, dev_handle, ep, intf, data, timeout):
        self._dev(dev_handle)
        with self.hw._lock:
            return self.hw.audio_write(bytes(data))

    def bulk_read(self, dev_handle, ep, intf, buff, timeout):
        self._dev(dev_handle)
        with self.hw._lock:
            reply = self.hw.audio_read(len(buff))
        buff[:len(reply)] = type(buff)(buff.typecode, reply)
        return len(reply)


# The stream half of the simulator lives in fake_stream.py; re-exported so `fake` is one import.
from kinect_io.usb.fake_stream import (FakeCameraLink, FakeIsoPacketSource, SceneFn,  # noqa: E402,F401
                                       default_scene, scene_from_source)

