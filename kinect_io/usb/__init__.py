"""The Kinect v1 over USB — the only package that imports usb, usb1 or libusb_package."""
