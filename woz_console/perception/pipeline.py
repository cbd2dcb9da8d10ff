"""The composed pipeline (paper Section II): frame -> parts -> static pose -> ellipsoids -> accessibility.

`Pipeline(config).process(frame)` is the one stateful wrapper around the pure steps; it works on
any source. Segmentation (steps 1-6) comes from foreground / initialisation / segmentation; with
``segmentation = "oracle"`` the ground-truth labels of synthetic frames replace them (to measure
steps 7-9 alone, scripts/evaluate.py). A static pose is classified from several frames of its
hold (PipelineSettings.pose_fits; its model is the detection frame's).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import cv2
import numpy as np

from kinect_io.body import PART_LABELS, PartLabel
from kinect_io.errors import InputError
from kinect_io.frames import RGBDFrame
from woz_console.perception import static_pose as sp
from woz_console.perception.accessibility import accessibility
from woz_console.perception.classification_config import (ClassificationConfig, StaticPoseConfig, read_toml_config,
                                                          config_from_mapping)
from woz_console.perception.ellipsoid_config import EllipsoidConfig
from woz_console.perception.ellipsoids import fit_parts
from woz_console.perception.reverse_tree import build_model
from woz_console.perception.floor_plane import FloorTrack, track_floor
from woz_console.perception.foreground import extract_foreground
from woz_console.perception.init_tracker import InitialisationTracker
from woz_console.perception.initialisation import estimate_vertical
from woz_console.perception.segmentation import segment_body_parts
from woz_console.perception.segmentation_config import SegmentationConfig
from woz_console.perception.arm_memory import ArmMemory, update_arm_memory
from woz_console.perception.nisa_features import combine_fits, nisa_features
from woz_console.perception.partial_sort import np_median
from woz_console.perception.types import (BodyParts, Box, EllipsoidModel, Foreground, FrameResult,
                                          Initialisation, NisaFeatures, StaticPose)


@dataclass(frozen=True)
class PipelineSettings:
    """[pipeline] section: how the steps are composed (ours)."""

    # "paper": segmentation steps 1-6 (II-C, II-D); "oracle": ground-truth labels (synthetic only).
    segmentation: str = "paper"
    # points sent to the 3D view per frame (subsampled person pixels)
    display_points: int = 5000
    # Fits per static pose: the detection frame's and up to pose_fits - 1 earlier frames of the
    # same hold, one every pose_fit_interval_s of held time (held 1, 2, 3 s: the frames of a
    # static pose all show that pose, paper II-E), combined by nisa_features.combine_fits
    # (median yaws and lean axis, arm votes). Ours: a fit's yaw varies by ~1.5 deg (sd) from frame
    # to frame of a hold (sensor noise, sway), against class bands 3 deg wide;
    # oracle labels, tuning seeds 1-6, 8-11 (360 holds): level 90.8 % on the detection frame
    # alone, 93.1 % with 4 fits; scripts/evaluate.py --oracle-only --seed 3 / --seed 12 (36 holds
    # each; with session 4's fit changes): level 86.1 -> 91.7 % on both. Each fit costs one
    # detection fit's CPU (fit_classify_ms) on its frame, 1 s apart. 1 = the detection frame only.
    pose_fits: int = 4
    pose_fit_interval_s: float = 1.0


@dataclass(frozen=True)
class PipelineConfig:
    """Everything the pipeline is configured by; every section loadable from one TOML file."""

    segmentation: SegmentationConfig = field(default_factory=SegmentationConfig)  # steps 1-6
    static_pose: StaticPoseConfig = field(default_factory=StaticPoseConfig)
    classification: ClassificationConfig = field(default_factory=ClassificationConfig)
    ellipsoids: EllipsoidConfig = field(default_factory=EllipsoidConfig)
    pipeline: PipelineSettings = field(default_factory=PipelineSettings)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, origin: str = "pipeline config") -> "PipelineConfig":
        """Sections [segmentation.*], [static_pose], [classification], [ellipsoids], [pipeline]."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise InputError(f"{origin}: unknown section(s) {', '.join(unknown)}; expected some of "
                             f"{', '.join(sorted(known))}")
        seg = SegmentationConfig()
        if "segmentation" in data:
            seg = SegmentationConfig.from_dict(data["segmentation"], origin=f"{origin} [segmentation]")
        settings = config_from_mapping(PipelineSettings, data.get("pipeline"), origin=f"{origin} [pipeline]")
        if settings.segmentation not in ("paper", "oracle"):
            raise InputError(f"{origin} [pipeline] segmentation must be \"paper\" or \"oracle\", "
                             f"got {settings.segmentation!r}")
        if settings.pose_fits < 1 or not settings.pose_fit_interval_s > 0:
            raise InputError(f"{origin} [pipeline] pose_fits must be >= 1 and pose_fit_interval_s > 0, got "
                             f"{settings.pose_fits} and {settings.pose_fit_interval_s}")
        ell = data.get("ellipsoids")
        if ell is not None:
            ell = {k: (dict(v) if k == "depth_ratio" else v) for k, v in ell.items()}
        return cls(segmentation=seg,
                   static_pose=config_from_mapping(StaticPoseConfig, data.get("static_pose"),
                                                   origin=f"{origin} [static_pose]"),
                   classification=config_from_mapping(ClassificationConfig, data.get("classification"),
                                                      origin=f"{origin} [classification]"),
                   ellipsoids=_ellipsoid_config(ell, origin=f"{origin} [ellipsoids]"),
                   pipeline=settings)

    @classmethod
    def from_toml(cls, path: str | Path) -> "PipelineConfig":
        data = read_toml_config(path, "pipeline config")
        return cls.from_dict(data, origin=str(path))


def _ellipsoid_config(data: Mapping[str, Any] | None, *, origin: str) -> EllipsoidConfig:
    if data is None:
        return EllipsoidConfig()
    data = dict(data)
    ratio = data.pop("depth_ratio", None)
    cfg = config_from_mapping(EllipsoidConfig, data, origin=origin)
    if ratio is not None:
        cfg = dataclasses.replace(cfg, depth_ratio={**cfg.depth_ratio, **{k: float(v) for k, v in ratio.items()}})
    return cfg


def parts_from_labels(labels: np.ndarray, *, notes: tuple[str, ...] = ()) -> BodyParts:
    """BodyParts from a PartLabel image (ground truth, or any labeller): one box per part."""
    boxes: dict[str, Box | None] = {}
    for name, label in PART_LABELS.items():
        mask = (labels == int(label)).astype(np.uint8)
        x, y, w, h = cv2.boundingRect(mask)
        boxes[name] = Box(x, y, x + w, y + h) if w > 0 else None
    return BodyParts(labels=labels, boxes=boxes, notes=notes)


def _part_pixels(labels: np.ndarray, depth_m: np.ndarray, boxes: Mapping[str, Box | None], name: str,
                 label: int):
    """The depths (> 0) of one part's pixels on the even rows and columns, and a function giving
    the rows and columns (in that half-resolution grid) of a slice of them.

    Searched inside the part's box when BodyParts has one (None = no pixels), else the frame.
    """
    if name in boxes and boxes[name] is None:
        return _NO_DEPTHS, None
    box = boxes.get(name)
    if box is None:
        v0, v1, u0, u1 = 0, (labels.shape[0] + 1) // 2, 0, (labels.shape[1] + 1) // 2
    else:  # the half-resolution cells whose even full-resolution pixel lies in the box
        v0, v1, u0, u1 = (box.y0 + 1) // 2, (box.y1 + 1) // 2, (box.x0 + 1) // 2, (box.x1 + 1) // 2
    lab = labels[2 * v0:2 * v1:2, 2 * u0:2 * u1:2]
    dep = depth_m[2 * v0:2 * v1:2, 2 * u0:2 * u1:2]
    mask = lab == label
    idx, z = np.flatnonzero(mask), dep[mask]  # (both in row-major order)
    keep = z > 0
    idx, z = idx[keep], z[keep]
    w = lab.shape[1]

    def rows_cols(k: slice) -> tuple[np.ndarray, np.ndarray]:
        vs, us = np.divmod(idx[k], w)
        return vs + v0, us + u0

    return z, rows_cols


_NO_DEPTHS = np.zeros(0)


def _ms(t0: int) -> float:
    # cv2's tick counter: a monotonic clock without the stdlib `time` (perception stays pure).
    return (cv2.getTickCount() - t0) * 1000.0 / cv2.getTickFrequency()


class Pipeline:
    """Stateful composition of the pure steps; one instance per source.

    `process` is called from one thread (the source thread); `request_reinitialise` may be called
    from any other thread (it only increments a counter that `process` compares, so no lock).
    """

    def __init__(self, config: PipelineConfig = PipelineConfig()) -> None:
        self.config = config
        self._oracle = config.pipeline.segmentation == "oracle"
        self._seg_config = config.segmentation
        self._reinit_requests = 0
        self._reinit_handled = 0
        self._reset()

    # -- control ------------------------------------------------------------------------------
    def request_reinitialise(self) -> None:
        """Forget the person (initialisation, pose, model); safe to call from another thread."""
        self._reinit_requests += 1

    def _reset(self) -> None:
        self._initialisation: Initialisation | None = None
        self._segment_init: Initialisation | None = None  # confirmed, or the held start pose's first measurement
        self._person: Initialisation | None = None  # the last confirmed initialisation (whose model / arm memory)
        self._static_state = sp.StaticTrackerState()
        self._arm_memory = ArmMemory()
        self._prior_model: EllipsoidModel | None = None
        self._current: StaticPose | None = None
        # fits on the current hold's earlier frames (features, model), and the hold's start
        self._hold_fits: list[tuple[NisaFeatures, EllipsoidModel]] = []
        self._hold_t0: float | None = None
        self._next_pose_id = getattr(self, "_next_pose_id", 0)
        self._init_tracker = InitialisationTracker(self._seg_config)
        self._floor_track = FloorTrack()  # the Kinect is fixed during a session: fit, then re-check
        self._init_state: Any = self._init_tracker.request_reinitialise(self._init_tracker.initial_state())

    @property
    def current_static_pose(self) -> StaticPose | None:
        return self._current

    # -- the per-frame work -------------------------------------------------------------------
    def process(self, frame: RGBDFrame) -> FrameResult:
        interrupted = None
        if self._reinit_requests != self._reinit_handled:
            self._reinit_handled = self._reinit_requests
            if self._current is not None:  # a held pose ends when the operator re-initialises
                interrupted = dataclasses.replace(self._current, t_end=frame.t_s)
            self._reset()
        timings: dict[str, float] = {}
        t_all = cv2.getTickCount()
        fg, init, init_state, parts, status = self._segment(frame, timings)

        t0 = cv2.getTickCount()
        boxes = parts.boxes if parts is not None else None
        h, w = frame.depth_m.shape
        self._static_state, upd = sp.update(self._static_state, boxes, frame.t_s, image_size=(w, h),
                                            config=self.config.static_pose)
        if parts is not None:
            self._remember_arms(frame, parts)
        timings["static_ms"] = _ms(t0)

        new_pose, ended = None, interrupted
        if upd.ended and self._current is not None:
            ended = dataclasses.replace(self._current, t_end=upd.t_end)
            self._current = None
        fit_init = init if init is not None else self._segment_init
        if not upd.detected:
            self._sample_hold(frame, parts, fit_init, upd, timings)
        if upd.detected and parts is not None and fit_init is not None:
            t0 = cv2.getTickCount()
            new_pose = self._static_pose(frame, parts, fit_init, upd)
            timings["fit_classify_ms"] = _ms(t0)
            self._current = new_pose
        if status == "":
            status = self._status(upd)
        t0 = cv2.getTickCount()
        pts, labs = self._display_points(frame, fg, parts)
        timings["points_ms"] = _ms(t0)
        timings["total_ms"] = _ms(t_all)
        return FrameResult(index=frame.index, t_s=frame.t_s, foreground=fg, parts=parts, initialisation=init,
                           init_state=init_state, held_s=upd.held_s, static_pose=self._current,
                           new_static_pose=new_pose, ended_static_pose=ended, points_cam_m=pts,
                           points_part=labs, timings_ms=timings, status=status)

    def finish(self) -> StaticPose | None:
        """The source ended: the held static pose (if any) ends at the last frame's time."""
        self._static_state, upd = sp.finish(self._static_state)
        if upd.ended and self._current is not None:
            ended = dataclasses.replace(self._current, t_end=upd.t_end)
            self._current = None
            return ended
        return None

    # -- steps ----------------------------------------------------------------------------------
    def _segment(self, frame: RGBDFrame, timings: dict[str, float]):
        """Steps 1-6 -> (foreground, initialisation, init_state, parts or None, status or "")."""
        t0 = cv2.getTickCount()
        if self._oracle:
            gt = frame.ground_truth
            if gt is None:
                empty = Foreground(np.zeros(frame.depth_m.shape, bool), False, "no ground truth")
                return empty, None, "lost", None, "oracle segmentation needs synthetic frames (ground truth)"
            labels = gt.labels
            mask = (labels > 0) & (frame.depth_m > 0)
            found = bool(mask.any())
            fg = Foreground(mask, found, "" if found else "nobody in view",
                            float(np.median(frame.depth_m[mask])) if found else 0.0, int(found))
            timings["foreground_ms"] = _ms(t0)
            if not found:
                return fg, self._initialisation, "lost", None, "nobody in view"
            if self._initialisation is None:
                self._initialisation = self._oracle_initialisation(frame, fg)
            parts = parts_from_labels(labels)
            timings["segment_ms"] = _ms(t0)
            return fg, self._initialisation, "done", parts, ""
        self._floor_track = track_floor(self._floor_track, frame, config=self._seg_config.floor)
        fg = extract_foreground(frame, config=self._seg_config, floor=self._floor_track.fit)
        timings["foreground_ms"] = _ms(t0)
        t1 = cv2.getTickCount()
        self._init_state, init = self._init_tracker.update(self._init_state, frame, fg, frame.t_s)
        if init is not None and init is not self._person:
            # a new person / re-initialised: forget them (not when the tracker restores the
            # person after a glitch or a re-identification: the same Initialisation returns)
            self._prior_model = None
            self._arm_memory = ArmMemory()
            self._person = init
        self._initialisation = init
        init_phase = self._init_state.phase
        timings["initialisation_ms"] = _ms(t1)
        if not fg.found:
            return fg, self._initialisation, init_phase, None, f"no single person: {fg.reason}"
        # While the start pose is being held but not yet confirmed, segment with that hold's first
        # measurement, so the static-pose clock runs from the hold's start: a start pose held
        # for 5 s is then a static pose too (II-C/II-E), not 1 s short of one.
        segment_init = self._initialisation
        if segment_init is None and init_phase == "holding":
            segment_init = getattr(self._init_state, "ref", None)
        self._segment_init = segment_init
        if segment_init is None:
            reason = getattr(self._init_state, "reason", "") or "waiting for the start pose"
            return fg, None, init_phase, None, reason
        t2 = cv2.getTickCount()
        parts = segment_body_parts(frame, initialisation=segment_init, config=self._seg_config,
                                   foreground=fg)
        timings["parts_ms"] = _ms(t2)
        timings["segment_ms"] = _ms(t0)
        return fg, self._initialisation, init_phase, parts, ""

    def _oracle_initialisation(self, frame: RGBDFrame, fg: Foreground) -> Initialisation:
        """Oracle mode: only the vertical is needed (estimate_vertical: floor, else body axis)."""
        up, source, _ = estimate_vertical(frame, fg, config=self._seg_config)
        nan = float("nan")
        return Initialisation(stature_m=nan, head_top_height_m=nan, shoulder_height_m=nan, waist_height_m=nan,
                              hip_height_m=nan, up_cam=tuple(float(x) for x in up), t_s=frame.t_s,
                              person_depth_m=fg.person_depth_m, vertical_source=source)

    def _remember_arms(self, frame: RGBDFrame, parts: BodyParts) -> None:
        """Per frame: where each lower arm is relative to the trunk's visible surface (arm memory).

        Every other pixel of every other row (the frame's even rows and columns), searched only
        inside each part's box (BodyParts.boxes bound their labels: segmentation.boxes_from_labels;
        the same pixels, in the same row-major order, as a search of the whole frame at a
        fraction of its cost; a box that is None means the part has no pixels).
        """
        labels, depth = parts.labels, frame.depth_m
        trunk, _ = _part_pixels(labels, depth, parts.boxes, "upper_trunk", PartLabel.UPPER_TRUNK)
        if trunk.size < 20:
            return
        trunk_z = float(np_median(trunk))  # (numpy's median without its overhead: partial_sort)
        cc = self.config.classification
        for side, label in (("left", PartLabel.LEFT_LOWER_ARM), ("right", PartLabel.RIGHT_LOWER_ARM)):
            z, vus = _part_pixels(labels, depth, parts.boxes, f"{side}_lower_arm", label)
            if z.size < 5:
                continue  # not visible: the memory keeps what it had
            rel = float(np_median(z)) - trunk_z
            # (a sample of its points, where it was: nisa_features.sighted_arm_class)
            k = slice(None, None, -(-z.size // cc.sighting_points))
            vs, us = vus(k)
            pts = frame.intrinsics.backproject(us * 2, vs * 2, z[k])
            self._arm_memory = update_arm_memory(self._arm_memory, side, rel, frame.t_s, points_cam_m=pts,
                                                 gap_s=cc.arm_memory_gap_s, max_age_s=cc.last_seen_max_s)

    def _sample_hold(self, frame: RGBDFrame, parts: BodyParts | None, init: Initialisation | None,
                     upd: sp.StaticUpdate, timings: dict[str, float]) -> None:
        """While a hold is building up to a static pose, fit every pose_fit_interval_s of it (see PipelineSettings)."""
        settings = self.config.pipeline
        if upd.t_start is None or upd.t_start != self._hold_t0:  # no hold, or a new one
            self._hold_fits, self._hold_t0 = [], upd.t_start
        # not while a static pose is held, nor on a frame that differs from the hold's reference
        # (a glitch the hold tolerates: max_glitch_s)
        if self._current is not None or parts is None or init is None or upd.t_start is None \
                or self._static_state.glitch_frames > 0:
            return
        n = len(self._hold_fits)
        if n >= settings.pose_fits - 1 or upd.held_s < settings.pose_fit_interval_s * (n + 1) - 1e-6:
            return
        t0 = cv2.getTickCount()
        self._hold_fits.append(self._fit(frame, parts, init, upd.t_start))
        timings["fit_classify_ms"] = _ms(t0)

    def _fit(self, frame: RGBDFrame, parts: BodyParts, init: Initialisation,
             hold_start_t_s: float | None = None) -> tuple[NisaFeatures, EllipsoidModel]:
        """One frame's model (occluded parts estimated from the prior model) and its features."""
        up = np.array(init.up_cam)
        model, points = fit_model_on_frame(frame, parts.labels, up_cam=up, previous=self._prior_model,
                                           config=self.config.ellipsoids)
        features = features_of_fit(model, points, up_cam=up, arm_memory=self._arm_memory, t_s=frame.t_s,
                                   config=self.config.classification, hold_start_t_s=hold_start_t_s)
        return features, model

    def _static_pose(self, frame: RGBDFrame, parts: BodyParts, init: Initialisation,
                     upd: sp.StaticUpdate) -> StaticPose:
        """Paper II-F, II-G: fit the model on the frame the pose turned static, then classify.

        The features combine this fit with the hold's earlier fits (_sample_hold; combine_fits);
        the model is this frame's.
        """
        features, model = self._fit(frame, parts, init, upd.t_start)
        self._prior_model = _merge_prior(self._prior_model, model)
        earlier = self._hold_fits if self._hold_t0 == upd.t_start else []
        features = combine_fits(earlier + [(features, model)], up_cam=np.array(init.up_cam),
                                config=self.config.classification)
        self._hold_fits, self._hold_t0 = [], None
        acc = accessibility(features)
        pose = StaticPose(pose_id=self._next_pose_id, t_start=float(upd.t_start), t_detected=float(upd.t_detected),
                          t_end=None, model=model, features=features, accessibility=acc,
                          frame_index=frame.index)
        self._next_pose_id += 1
        return pose

    def _status(self, upd: sp.StaticUpdate) -> str:
        if self._current is not None:
            a = self._current.accessibility
            finer = f" ({a.finer})" if a.finer is not None else ""
            return f"static pose #{self._current.pose_id}: level {a.level}{finer}"
        return f"holding {upd.held_s:.1f} s of {self.config.static_pose.hold_s:.0f} s"

    def _display_points(self, frame: RGBDFrame, fg: Foreground, parts: BodyParts | None):
        mask = fg.mask & (frame.depth_m > 0) if fg.mask is not None else None
        count = int(np.count_nonzero(mask)) if mask is not None else 0
        if count == 0:
            return np.zeros((0, 3), np.float32), np.zeros((0,), np.uint8)
        # A regular pixel grid (not every k-th pixel of the list) keeps the view evenly covered.
        stride = max(1, int(np.ceil(np.sqrt(count / self.config.pipeline.display_points))))
        vs, us = np.nonzero(mask[::stride, ::stride])
        vs, us = vs * stride, us * stride
        pts = frame.intrinsics.backproject(us, vs, frame.depth_m[vs, us]).astype(np.float32)
        labs = parts.labels[vs, us].astype(np.uint8) if parts is not None else np.zeros(len(us), np.uint8)
        return pts, labs


def fit_model_on_frame(frame: RGBDFrame, labels: np.ndarray, *, up_cam: np.ndarray,
                       previous: EllipsoidModel | None = None,
                       config: EllipsoidConfig = EllipsoidConfig()) -> tuple[EllipsoidModel, dict[str, np.ndarray]]:
    """Fit the seven parts of one labelled frame; returns the model and each part's fitted points."""
    fits, points = fit_parts(frame.depth_m, labels, frame.intrinsics, config=config, up_cam=up_cam)
    return build_model(fits, up_cam=up_cam, previous=previous), points


def features_of_fit(model: EllipsoidModel, points: dict[str, np.ndarray], *, up_cam: np.ndarray,
                    arm_memory: ArmMemory = ArmMemory(), t_s: float = 0.0,
                    config: ClassificationConfig = ClassificationConfig(),
                    hold_start_t_s: float | None = None) -> NisaFeatures:
    """Paper II-G on a fitted model and the points each part was fitted to (fit_model_on_frame)."""
    return nisa_features(model, up_cam=up_cam, upper_trunk_points_cam=points["upper_trunk"],
                         arm_memory=arm_memory, t_s=t_s, config=config,
                         lower_arm_points_cam={s: points[f"{s}_lower_arm"] for s in ("left", "right")},
                         hold_start_t_s=hold_start_t_s)


def _merge_prior(prior: EllipsoidModel | None, model: EllipsoidModel) -> EllipsoidModel:
    """Keep the latest *fitted* ellipsoid of every part (what occluded parts are estimated from)."""
    parts = dict(prior.parts) if prior is not None else {}
    parts.update({n: e for n, e in model.parts.items() if not e.estimated})
    return EllipsoidModel(parts=parts)
