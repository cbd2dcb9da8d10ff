"""The Kinect panel: tilt slider, LED dropdown, accelerometer tilt readout and sensor status."""

from __future__ import annotations

import logging
import math
import threading
from typing import Any, Callable

from kinect_io.errors import DeviceNotAvailable
from kinect_io.kinect.tilt import MAX_TILT_DEG, LedState, TiltState

log = logging.getLogger(__name__)

LED_LABELS = {"off": LedState.OFF, "green": LedState.GREEN, "red": LedState.RED, "yellow": LedState.YELLOW,
              "blink green": LedState.BLINK_GREEN, "blink red/yellow": LedState.BLINK_RED_YELLOW}
REFRESH_S = 0.5  # accelerometer readout rate: enough to watch the motor settle


def format_readout(state: TiltState | None, status_message: str, error: str = "") -> str:
    """Markdown for the readout: sensor status, accelerometer pitch/roll, motor angle."""
    lines = [f"**Sensor:** {status_message}"]
    if error:
        lines.append(f"**Tilt/LED:** {error}")
    if state is not None:
        pitch, roll = state.pitch_deg, state.roll_deg
        if not math.isnan(pitch):
            lines.append(f"**Accelerometer:** pitch {pitch:+.1f}°, roll {roll:+.1f}° "
                         f"(g = {', '.join(f'{g:+.2f}' for g in state.accel_g)})")
        motor = "unknown" if state.motor_tilt_deg is None else f"{state.motor_tilt_deg:+.1f}°"
        lines.append(f"**Motor:** {motor} ({state.status.name.lower()})")
    return "  \n".join(lines)


class DevicePanel:
    """Handles of the panel; ``refresh()`` re-reads the accelerometer (a thread calls it)."""

    def __init__(self, gui: Any, source: Any, *, can_control: Callable[[Any], bool] | None = None,
                 order: float | None = None) -> None:
        self.source = source
        self.controls = source.controls
        self._can_control = can_control
        self._lock = threading.Lock()  # GUI callbacks run on a thread pool
        self._error = ""
        with gui.add_folder("Kinect", order=order):
            self.readout = gui.add_markdown(format_readout(None, source.status.message))
            self.tilt = gui.add_slider("Tilt (°)", min=-MAX_TILT_DEG, max=MAX_TILT_DEG, step=1.0, initial_value=0.0,
                                       hint="Motor tilt; the accelerometer readout shows where it settled")
            self.led = gui.add_dropdown("LED", tuple(LED_LABELS), initial_value="green")
        self.tilt.on_update(self._on_tilt)
        self.led.on_update(self._on_led)
        self._stop = threading.Event()
        source.add_status_listener(lambda _status: self.refresh(read=False))
        self._thread = threading.Thread(target=self._loop, name="kinect-panel", daemon=True)
        self._thread.start()

    def _allowed(self, event: Any) -> bool:
        client = getattr(event, "client", None)
        return self._can_control is None or bool(self._can_control(client))

    def _run(self, what: str, fn: Callable[[], None]) -> None:
        try:
            fn()
            self._error = ""
        except DeviceNotAvailable as exc:
            self._error = str(exc)
        except Exception as exc:  # noqa: BLE001 - a USB hiccup must not kill the GUI callback pool
            log.exception("Kinect %s failed", what)
            self._error = f"{what} failed: {exc}"
        self.refresh(read=False)

    def _on_tilt(self, event: Any) -> None:
        if self._allowed(event):
            self._run("tilt", lambda: self.controls.set_tilt_deg(float(self.tilt.value)))

    def _on_led(self, event: Any) -> None:
        if self._allowed(event):
            self._run("LED", lambda: self.controls.set_led(LED_LABELS[self.led.value]))

    def refresh(self, *, read: bool = True) -> None:
        with self._lock:
            state = None
            if read and self.controls.available:
                try:
                    state = self.controls.read_state()
                except DeviceNotAvailable as exc:
                    self._error = str(exc)
            elif not self.controls.available:
                self._error = self.controls.reason
            if state is not None or not read:
                self._last_state = state if state is not None else getattr(self, "_last_state", None)
            self.readout.content = format_readout(getattr(self, "_last_state", None),
                                                  self.source.status.message, self._error)

    def _loop(self) -> None:
        while not self._stop.wait(REFRESH_S):
            if getattr(self.source, "_closed", False):
                return
            self.refresh()

    def close(self) -> None:
        self._stop.set()


def add_device_panel(gui: Any, source: Any, **kwargs: Any) -> DevicePanel:
    """Add the Kinect panel for a device source (``source.kind == "device"``)."""
    return DevicePanel(gui, source, **kwargs)
