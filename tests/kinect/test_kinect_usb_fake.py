"""Device classes against a fake pyusb backend that speaks the documented protocol."""

import errno
import struct

import pytest
import usb.core

from kinect_io.errors import DeviceNotAvailable
from kinect_io.kinect.tilt import LedState
from kinect_io.usb import camera as cam
from kinect_io.usb import discovery, fake, firmware, motor, session


def _hw(**kw):
    hw = fake.FakeKinectHardware(**kw)
    return hw, fake.FakeBackend(hw)


def _connect(hw, backend, **kw):
    return session.connect("", backend=backend, read_registration=kw.pop("read_registration", True),
                           camera_opener=lambda k: fake.FakeCameraLink(k.camera, hw), **kw)


@pytest.mark.parametrize("model,pid", [(discovery.KinectModel.K1414, 0x02AE), (discovery.KinectModel.K1473, 0x02AE),
                                       (discovery.KinectModel.K4W, 0x02BF)])
def test_discovery_finds_camera_and_siblings(model, pid):
    hw, backend = _hw(model=model)
    (k,) = discovery.find_kinects(backend)
    assert k.model is model and k.camera.idProduct == pid
    assert (k.motor is not None) == (model is discovery.KinectModel.K1414)
    assert k.audio is not None
    assert "bus 1" in k.describe()


def test_no_device_and_bad_index_are_one_line():
    hw, backend = _hw()
    hw.unplug()
    with pytest.raises(DeviceNotAvailable) as exc:
        session.connect("", backend=backend)
    assert "no Kinect v1 found" in str(exc.value) and "\n" not in str(exc.value)
    hw.replug()
    with pytest.raises(DeviceNotAvailable, match="only 1 Kinect"):
        discovery.select(discovery.find_kinects(backend), "3")


def test_command_channel_polls_until_reply_and_checks_tags():
    hw, backend = _hw(empty_polls=3)
    (k,) = discovery.find_kinects(backend)
    c = cam.CameraCommander(cam.PyusbControl(k.camera))
    c.write_register(0x0C, 0x00)
    assert c.read_register(0x0C) == 0 and c.tag == 2
    assert hw.commands == [cam.OPCODE_WRITE_REGISTER, cam.OPCODE_READ_REGISTER]
    hw.empty_polls = 0
    c.tag = 7
    hw_reply = hw._camera_reply_body  # a camera answering with the wrong tag is caught

    def bad_tag(data):
        n = hw.__class__.camera_out(hw, data)
        hw._reply = hw._reply[:6] + struct.pack("<H", 99) + hw._reply[8:]
        return n
    hw.camera_out = bad_tag
    with pytest.raises(cam.CommandError, match="tag 99"):
        c.write_register(0x05, 1)
    assert hw_reply


def test_camera_init_sequence_and_registration_params():
    hw, backend = _hw()
    s = _connect(hw, backend)
    # the registers libfreenect writes to start 11-bit depth and Bayer colour at 640x480, 30 Hz
    assert hw.register_writes == list(cam.START_DEPTH_11BIT_640_30 + cam.START_BAYER_640_30)
    assert hw.depth_streaming and hw.video_streaming
    assert not hw.kernel_driver_on_camera  # gspca_kinect detached
    reg = s.registration
    assert reg.zero_plane.reference_distance_mm == pytest.approx(120.0)
    assert reg.const_shift == 200 and reg.reg_info["ax"] == 100 and len(reg.to_dict()["reg_info"]) == 29
    s.close()
    assert not hw.depth_streaming and not hw.video_streaming


def test_motor_1414_tilt_led_state():
    hw, backend = _hw(accel_counts=(10, 800, -30))
    s = _connect(hw, backend, read_registration=False)
    m = s.motor
    assert isinstance(m, motor.Motor1414)
    m.set_tilt_deg(12.5)
    assert hw.tilt_deg == 12.5 and hw.motor_requests[-1] == (motor.REQ_SET_TILT, 25)
    m.set_tilt_deg(-50)
    assert hw.tilt_deg == -31.0
    m.set_led(LedState.BLINK_GREEN)
    assert hw.led == 4
    st = m.read_state()
    assert st.accel_counts == (10, 800, -30) and st.motor_tilt_deg == -31.0
    s.close()


def test_1473_without_firmware_streams_but_says_why_no_tilt(monkeypatch, tmp_path):
    monkeypatch.delenv(firmware.ENV_VAR, raising=False)
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(firmware, "SEARCH_DIRS", (".", "~/.libfreenect"))
    hw, backend = _hw(model=discovery.KinectModel.K1473)
    s = _connect(hw, backend, read_registration=False)
    assert s.motor is None and "audios.bin" in s.motor_unavailable and firmware.ENV_VAR in s.motor_unavailable
    assert hw.depth_streaming
    s.close()
    with pytest.raises(DeviceNotAvailable, match="not found"):
        firmware.find_firmware(tmp_path / "nope.bin")


def _firmware_image(body: bytes) -> bytes:
    header = struct.pack("<IHHHHIII", 0xCA77F00D, 2, 1, 0, 0, 0x80000, 0, 0x80000)
    image = bytearray(header + body)
    struct.pack_into("<I", image, 16, len(image))  # size covers header + body, as in audios.bin
    return bytes(image)


def test_1473_firmware_upload_then_motor_over_audio(tmp_path, monkeypatch):
    image = _firmware_image(bytes(range(256)) * 200)  # > one 16 KiB page
    fw_path = tmp_path / "audios.bin"
    fw_path.write_bytes(image)
    monkeypatch.setenv(firmware.ENV_VAR, str(fw_path))
    monkeypatch.setattr(firmware.time, "sleep", lambda s: None)
    hw, backend = _hw(model=discovery.KinectModel.K1473, accel_counts=(1, 810, 5))
    s = _connect(hw, backend, read_registration=False)
    assert hw.firmware_loaded and bytes(hw.firmware_bytes) == image
    assert hw.audio_commands.count(firmware.CMD_WRITE_PAGE) == -(-len(image) // firmware.PAGE_BYTES) and firmware.CMD_JUMP in hw.audio_commands
    assert isinstance(s.motor, motor.AudioMotor), s.motor_unavailable
    s.motor.set_tilt_deg(-7)
    s.motor.set_led(LedState.RED)
    assert hw.tilt_deg == -7 and hw.led == 4  # alt LED code for solid red (3 = green was the keep-alive)
    st = s.motor.read_state()
    assert st.accel_counts == (1, 810, 5) and st.motor_tilt_deg == -7
    s.close()


def test_truncated_firmware_file_is_one_line(tmp_path):
    with pytest.raises(DeviceNotAvailable, match="header declares"):
        firmware.parse_firmware(_firmware_image(b"x" * 100)[:50], "audios.bin")


@pytest.mark.parametrize("setup,needle", [
    (dict(open_errno=errno.EACCES), "51-kinect.rules"),
    (dict(open_errno=errno.EACCES), "plugdev"),
    (dict(detach_errno=errno.EBUSY), "gspca_kinect"),
])
def test_permission_and_busy_errors_name_the_fix(setup, needle):
    hw, backend = _hw(**setup)
    with pytest.raises(DeviceNotAvailable) as exc:
        _connect(hw, backend)
    msg = str(exc.value)
    assert needle in msg and "\n" not in msg and "045e:02ae" in msg


def test_unplugged_device_maps_to_gone():
    hw, backend = _hw()
    (k,) = discovery.find_kinects(backend)
    c = cam.CameraCommander(cam.PyusbControl(k.camera))
    hw.unplug()
    with pytest.raises(usb.core.USBError) as exc:
        c.write_register(0x06, 0)
    assert "disappeared" in str(discovery.usb_errors.device_error("camera", exc.value))


def test_usb1_errors_map_to_the_same_lines():
    from kinect_io.usb._libusb import import_usb1
    from kinect_io.usb.errors import classify, device_error
    usb1 = import_usb1()
    assert classify(usb1.USBErrorAccess()) == "access"
    assert classify(usb1.USBErrorBusy()) == "busy"
    assert classify(usb1.USBErrorNoDevice()) == "gone"
    assert classify(usb1.USBErrorIO()) == "other"
    assert "USB error" in str(device_error("Kinect camera", usb1.USBErrorIO()))
