"""Pure parsers for the Kinect v1 wire formats: packets, 11-bit depth, Bayer colour, frames."""
