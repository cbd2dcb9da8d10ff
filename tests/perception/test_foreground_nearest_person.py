"""The nearest person wins over a farther person-like object when the person is split by a depth edge (paper II-C)."""
import numpy as np

from kinect_io.synthetic import evaluation_scenarios
from woz_console.perception.foreground import extract_foreground
from woz_console.perception.segmentation_config import SegmentationConfig


def test_split_person_nearer_than_a_cabinet_is_the_foreground():
    # Tuning seed 5, hold 9 (hands clasped in front at 2.4 m): the clasped hands cut the person
    # into an upper body and two legs, none person-sized alone, while a cabinet 1.5 m behind
    # them passed every test on its own and was taken instead (IoU with the person 0.0).
    ev = evaluation_scenarios(seed=5, n_poses=10, per_person=5)
    hold = {h.hold_id: h for h in ev.holds}[9]
    assert hold.arm_config == "hands_clasped_front"
    frame = ev.open(realtime=False).read_frame(int((hold.t_start_s + 2.0) * 30))
    fg = extract_foreground(frame, config=SegmentationConfig())
    person = frame.ground_truth.labels > 0
    assert fg.found, fg.reason
    assert abs(fg.person_depth_m - float(np.median(frame.depth_m[person]))) < 0.1
    iou = np.count_nonzero(fg.mask & person) / np.count_nonzero(fg.mask | person)
    assert iou > 0.9
