"""A seeded synthetic frame's trunk class under several ellipsoid configs, fitted on its ground-truth labels."""
from __future__ import annotations

import numpy as np

from kinect_io.synthetic import evaluation_scenarios
from woz_console.perception.ellipsoids import fit_parts
from woz_console.perception.nisa_features import trunk_orientation


def trunk_classes(seed: int, frame_index: int, part: str, configs):
    """(ground truth, [the part's T/N/A class per config]) of frame_index of evaluate.py's
    --poses 30 set for seed, fitted on its ground-truth labels and true vertical."""
    ev = evaluation_scenarios(seed=seed, n_poses=30, per_person=5)
    frame = ev.open(realtime=False).read_frame(frame_index)
    gt = frame.ground_truth
    up = np.asarray(gt.extra["up_cam"], float)
    classes = []
    for config in configs:
        fits, _ = fit_parts(frame.depth_m, gt.labels, frame.intrinsics, config=config, up_cam=up)
        classes.append(trunk_orientation(fits[part], up, name=part.replace("_", " ")).value)
    return gt, classes
