"""Find and load one libusb-1.0 for both pyusb and python-libusb1 (usb1)."""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
from pathlib import Path

from kinect_io.errors import DeviceNotAvailable


@functools.cache
def library_path() -> str:
    """Path of the libusb-1.0 shared library: the libusb-package wheel's, else the system's."""
    try:
        import libusb_package

        path = libusb_package.get_library_path()
        if path and Path(path).is_file():
            return str(path)
    except ImportError:  # pragma: no cover - a pinned dependency, but stay usable without it
        pass
    found = ctypes.util.find_library("usb-1.0")
    if found:
        return found
    raise DeviceNotAvailable("libusb-1.0 not found: `pip install libusb-package` or `apt-get install libusb-1.0-0`")


@functools.cache
def preload() -> ctypes.CDLL:
    """Load the library once, globally.

    usb1 loads libusb by soname ("libusb-1.0.so.0") as soon as it is imported; the dynamic
    loader returns an already-loaded library with that soname, so loading ours first makes
    usb1 and pyusb share one copy even when the system has none.
    """
    return ctypes.CDLL(library_path(), mode=ctypes.RTLD_GLOBAL)


def pyusb_backend():
    """pyusb's libusb1 backend bound to the same library."""
    preload()
    import usb.backend.libusb1

    backend = usb.backend.libusb1.get_backend(find_library=lambda _name: library_path())
    if backend is None:
        raise DeviceNotAvailable(f"libusb-1.0 at {library_path()} could not be loaded by pyusb")
    return backend


def import_usb1():
    """The usb1 module, with our libusb preloaded."""
    preload()
    import usb1

    return usb1
