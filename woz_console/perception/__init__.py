"""The paper's pipeline (McColl & Nejat 2012, Section II), pure: arrays and frozen dataclasses in, new ones out."""

from woz_console.perception.table_ii import Lean as Lean
from woz_console.perception.table_ii import Level as Level
from woz_console.perception.table_ii import Orientation as Orientation
from woz_console.perception.table_ii import accessibility_level as accessibility_level
from woz_console.perception.table_ii import classify as classify
from woz_console.perception.table_ii import combine_arms as combine_arms
from woz_console.perception.table_ii import finer_scale as finer_scale
from woz_console.perception.types import UNKNOWN as UNKNOWN
from woz_console.perception.types import Accessibility as Accessibility
from woz_console.perception.types import BodyParts as BodyParts
from woz_console.perception.types import Box as Box
from woz_console.perception.types import EllipsoidModel as EllipsoidModel
from woz_console.perception.types import Feature as Feature
from woz_console.perception.types import Foreground as Foreground
from woz_console.perception.types import FrameResult as FrameResult
from woz_console.perception.types import Initialisation as Initialisation
from woz_console.perception.types import NisaFeatures as NisaFeatures
from woz_console.perception.types import SkinRegion as SkinRegion
from woz_console.perception.types import SkinRegions as SkinRegions
from woz_console.perception.types import StaticPose as StaticPose

# --- segmentation steps (foreground, initialisation, skin, regions, separation, trunks) ---
from woz_console.perception.foreground import FloorFailure as FloorFailure
from woz_console.perception.foreground import FloorPlane as FloorPlane
from woz_console.perception.foreground import extract_foreground as extract_foreground
from woz_console.perception.foreground import fit_floor_plane as fit_floor_plane
from woz_console.perception.initialisation import InitFailure as InitFailure
from woz_console.perception.initialisation import InitialisationTracker as InitialisationTracker
from woz_console.perception.initialisation import InitTrackerState as InitTrackerState
from woz_console.perception.initialisation import detect_initialisation as detect_initialisation
from woz_console.perception.initialisation import estimate_vertical as estimate_vertical
from woz_console.perception.segmentation import PART_NAMES as PART_NAMES
from woz_console.perception.segmentation import boxes_from_labels as boxes_from_labels
from woz_console.perception.segmentation import segment_body_parts as segment_body_parts
from woz_console.perception.segmentation_config import SegmentationConfig as SegmentationConfig
from woz_console.perception.separation import HeadAndLowerArms as HeadAndLowerArms
from woz_console.perception.separation import separate_regions as separate_regions
from woz_console.perception.separation import split_delaunay as split_delaunay
from woz_console.perception.separation import split_major_axis as split_major_axis
from woz_console.perception.skin import detect_skin as detect_skin
from woz_console.perception.skin_regions import classify_skin_regions as classify_skin_regions
from woz_console.perception.skin_regions import table_i_case as table_i_case
from woz_console.perception.trunks import segment_trunks as segment_trunks

# --- static pose, ellipsoids, NISA features, pipeline ---
from woz_console.perception.accessibility import accessibility as accessibility
from woz_console.perception.classification_config import ClassificationConfig as ClassificationConfig
from woz_console.perception.classification_config import StaticPoseConfig as StaticPoseConfig
from woz_console.perception.ellipsoids import EllipsoidConfig as EllipsoidConfig
from woz_console.perception.ellipsoids import FitFailure as FitFailure
from woz_console.perception.ellipsoids import build_model as build_model
from woz_console.perception.ellipsoids import fit_ellipsoid as fit_ellipsoid
from woz_console.perception.ellipsoids import fit_parts as fit_parts
from woz_console.perception.nisa_features import ArmMemory as ArmMemory
from woz_console.perception.nisa_features import arm_class as arm_class
from woz_console.perception.nisa_features import lean_from_centres as lean_from_centres
from woz_console.perception.nisa_features import nisa_features as nisa_features
from woz_console.perception.nisa_features import orientation_from_yaw as orientation_from_yaw
from woz_console.perception.nisa_features import trunk_yaw_deg as trunk_yaw_deg
from woz_console.perception.pipeline import Pipeline as Pipeline
from woz_console.perception.pipeline import PipelineConfig as PipelineConfig
from woz_console.perception.pipeline import PipelineSettings as PipelineSettings
from woz_console.perception.pipeline import fit_model_on_frame as fit_model_on_frame
from woz_console.perception.pipeline import parts_from_labels as parts_from_labels
from woz_console.perception.static_pose import StaticTrackerState as StaticTrackerState
from woz_console.perception.static_pose import StaticUpdate as StaticUpdate
