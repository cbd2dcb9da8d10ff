"""The skeleton baseline (issue #7): NISA accessibility from 12 joints (a joints file or BlazePose on our crop)."""

from woz_console.skeleton.baseline import SkeletonBaseline as SkeletonBaseline
from woz_console.skeleton.baseline import SkeletonBaselineConfig as SkeletonBaselineConfig
from woz_console.skeleton.baseline import SkeletonResult as SkeletonResult
from woz_console.skeleton.baseline import segment_boxes as segment_boxes
from woz_console.skeleton.baseline import skeleton_static_pose as skeleton_static_pose
from woz_console.skeleton.baseline import static_poses_from_skeletons as static_poses_from_skeletons
from woz_console.skeleton.blazepose import BlazePoseConfig as BlazePoseConfig
from woz_console.skeleton.blazepose import BlazePoseLandmarker as BlazePoseLandmarker
from woz_console.skeleton.blazepose import Landmarks2D as Landmarks2D
from woz_console.skeleton.blazepose import lift_to_skeleton as lift_to_skeleton
from woz_console.skeleton.compare import SkeletonAtStaticPoses as SkeletonAtStaticPoses
from woz_console.skeleton.features import SkeletonFeatureConfig as SkeletonFeatureConfig
from woz_console.skeleton.features import classify_skeleton as classify_skeleton
from woz_console.skeleton.features import skeleton_features as skeleton_features
from woz_console.skeleton.joints import JOINT_NAMES as JOINT_NAMES
from woz_console.skeleton.joints import Skeleton as Skeleton
from woz_console.skeleton.joints import iter_joints_jsonl as iter_joints_jsonl
from woz_console.skeleton.joints import read_joints_jsonl as read_joints_jsonl
from woz_console.skeleton.live import LiveSkeleton as LiveSkeleton
from woz_console.skeleton.live import SkeletonView as SkeletonView
from woz_console.skeleton.model_files import model_path as model_path
from woz_console.skeleton.overlay import draw_skeleton as draw_skeleton
from woz_console.skeleton.overlay import level_text as level_text
