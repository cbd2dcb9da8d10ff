"""The rerun entity paths and timelines of a woz-console recording (docs/conventions.md, "Entity paths (rerun)")."""

from __future__ import annotations

# Recording format version (Pupil-style: bump on any change a reader must know about).
RECORDING_FORMAT_VERSION = 1
APPLICATION_ID = "woz_console"

# Timelines. "frame" = the source's frame index (sequence); "source_time" = the source clock
# t_s as a duration (seconds since the source clock's zero; TUM clocks are Unix-based, synthetic
# starts at 0, so a duration suits both); "wall_time" = Unix time when it was logged/happened.
TL_FRAME = "frame"
TL_SOURCE = "source_time"
TL_WALL = "wall_time"

# Static session data.
SESSION = "session"                       # AnyValues: metadata (participant, config, hashes...)
RECORDER_SUMMARY = "session/recorder"     # AnyValues at close: frames logged/dropped, clean close

# Sensor -> processing stages (rerun examples' style). The world frame IS the camera frame
# (OpenCV: x right, y down, z forward), so 3D data needs no transform.
WORLD = "world"
CAMERA = "world/camera"                   # Pinhole (static)
RGB = "world/camera/rgb"                  # EncodedImage, JPEG, every logged frame
DEPTH = "world/camera/depth"              # EncodedDepthImage, 16-bit PNG, mm, every Nth frame
FOREGROUND_BOX = "world/camera/foreground"  # Boxes2D: the person's extent
SKIN = "world/camera/skin"                # Boxes2D per skin region, labelled with its Table I case
PART_LABELS = "world/camera/parts/labels"  # SegmentationImage of PartLabel ids, every Nth frame
PART_BOXES = "world/camera/parts/boxes"   # Boxes2D, paper colours, every frame
POINTS = "world/person/points"            # Points3D, downsampled, coloured by part
ELLIPSOIDS = "world/person/ellipsoids"    # Ellipsoids3D of the current static pose

# Analysis on the timeline.
NISA = "nisa"
LEVEL = "nisa/level"                      # Scalars 1..4 (I..IV) while a static pose is held
FINER = "nisa/finer"                      # Scalars 1..12
HELD = "nisa/held_s"                      # Scalars: how long the current pose has been held
FEATURES = "nisa/features"                # TextLog + AnyValues per static pose
STAGE_INDEX = "nisa/stage"                # Scalars: stage number (1..4 in study order, 0 = none), steps at stage events
TIMINGS = "pipeline/timings"              # Scalars, one series per pipeline step (names static), ms
STATUS = "pipeline/status"                # TextLog when the pipeline's status line changes

# The skeleton baseline (issue 7), logged beside ours by SessionRecorder.log_skeleton.
SKELETON_2D = "world/camera/skeleton"     # Points2D joints + LineStrips2D bones, image px
SKELETON_JOINTS = "world/skeleton"        # Points3D joints + LineStrips3D bones, camera frame m
SKELETON_LEVEL = "skeleton/level"         # Scalars 1..4 when the skeleton's level is known
SKELETON_FINER = "skeleton/finer"         # Scalars 1..12
SKELETON_POSES = "skeleton/poses"         # TextLog + AnyValues: the skeleton's level at one of our static poses
SKELETON_STATUS = "skeleton/status"       # TextLog: why the skeleton's level is UNKNOWN

# Events: one entity per family; each row carries TextLog + AnyValues(kind, seq, actor, record_json).
EVENTS = "events"
EVENT_FAMILIES = ("operator", "stage", "robot", "session", "pose", "pipeline", "sensor")

PAPER_LEVELS = ("I", "II", "III", "IV")
LEVEL_VALUE = {name: i + 1 for i, name in enumerate(PAPER_LEVELS)}


def event_family(kind: str) -> str:
    """The events/<family> entity an event kind belongs to."""
    head = kind.split(".")[0]
    if head in ("behaviour", "estop", "say", "note", "cue", "outcome", "timer", "loop"):
        return "operator"
    if head == "stage":
        return "stage"
    if head == "robot":
        return "robot"
    if head == "session":
        return "session"
    if head == "pose":
        return "pose"
    if head == "init":
        return "pipeline"
    if head == "sensor":
        return "sensor"
    return "operator"


def event_entity(kind: str) -> str:
    return f"{EVENTS}/{event_family(kind)}"
