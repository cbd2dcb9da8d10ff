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

# --- static pose, ellipsoids, NISA features, pipeline ---
