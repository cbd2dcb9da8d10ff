"""The synthetic RGB-D scene: an articulated person in a lab, Kinect v1 depth, per-frame ground truth."""

from kinect_io.synthetic.appearance import CHAI_NGAN_CB as CHAI_NGAN_CB
from kinect_io.synthetic.appearance import CHAI_NGAN_CR as CHAI_NGAN_CR
from kinect_io.synthetic.appearance import N_SKIN_TONES as N_SKIN_TONES
from kinect_io.synthetic.appearance import in_chai_ngan as in_chai_ngan
from kinect_io.synthetic.arms import ARM_CONFIGS as ARM_CONFIGS
from kinect_io.synthetic.arms import EXPECTED_ARMS as EXPECTED_ARMS
from kinect_io.synthetic.evaluation import HoldTruth as HoldTruth
from kinect_io.synthetic.evaluation import evaluation_scenarios as evaluation_scenarios
from kinect_io.synthetic.evaluation import hold_truths as hold_truths
from kinect_io.synthetic.kinect_depth import DEFAULT_KINECT as DEFAULT_KINECT
from kinect_io.synthetic.kinect_depth import KinectDepthConfig as KinectDepthConfig
from kinect_io.synthetic.scenarios import KEYS as KEYS
from kinect_io.synthetic.scenarios import SCENARIOS as SCENARIOS
from kinect_io.synthetic.scenarios import build_scenario as build_scenario
from kinect_io.synthetic.scenarios import parse_spec as parse_spec
from kinect_io.synthetic.source import SyntheticSource as SyntheticSource
from kinect_io.synthetic.source import open_synthetic as open_synthetic
