"""Sources of registered RGB-D frames: frame types, synthetic scene, recordings, the Kinect v1."""

from kinect_io.body import MODEL_PARTS as MODEL_PARTS
from kinect_io.body import PART_COLORS_RGB as PART_COLORS_RGB
from kinect_io.body import PART_LABELS as PART_LABELS
from kinect_io.body import Ellipsoid as Ellipsoid
from kinect_io.body import GroundTruth as GroundTruth
from kinect_io.body import PartLabel as PartLabel
from kinect_io.errors import DeviceNotAvailable as DeviceNotAvailable
from kinect_io.errors import InputError as InputError
from kinect_io.errors import SourceError as SourceError
from kinect_io.frames import KINECT_V1_INTRINSICS as KINECT_V1_INTRINSICS
from kinect_io.frames import CameraIntrinsics as CameraIntrinsics
from kinect_io.frames import RGBDFrame as RGBDFrame
from kinect_io.source import FrameSource as FrameSource
from kinect_io.source import open_source as open_source
