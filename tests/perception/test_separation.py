"""Step 5 (paper II-D-1): Case 3a major-axis split, Case 3b/4 Delaunay neck split, the person's left/right."""

import dataclasses

import cv2
import numpy as np

from p1_constructed_scene import person_frame
from kinect_io.body import PartLabel
from kinect_io.frames import KINECT_V1_INTRINSICS as K
from woz_console.perception.foreground import extract_foreground
from woz_console.perception.segmentation_config import SegmentationConfig
from woz_console.perception.delaunay_split import split_delaunay
from woz_console.perception.forearm_strips import split_major_axis
from woz_console.perception.separation import separate_regions
from woz_console.perception.skin import detect_skin
from woz_console.perception.skin_regions import classify_skin_regions
from woz_console.perception.types import SkinRegion, SkinRegions, Box

CFG = SegmentationConfig()


def _iou(a, b):
    return (a & b).sum() / max(1, (a | b).sum())


def _best_match(pieces, truth):
    return max(_iou(p, truth) for p in pieces)


def test_major_axis_split_of_stacked_forearms():
    m = np.zeros((240, 320), np.uint8)
    cv2.rectangle(m, (60, 100), (260, 115), 1, -1)
    cv2.rectangle(m, (60, 116), (260, 131), 1, -1)
    a, b = split_major_axis(m > 0)
    top = np.zeros_like(a)
    top[100:116, 60:261] = True
    assert _best_match((a, b), top) > 0.9
    assert not (a & b).any() and ((a | b) == (m > 0)).all()


# An arm at 2 m with the bare upper arm below a short sleeve above its elbow: the upper arm
# 24 px broad, the elbow 12 px, the forearm 16 px (a notch on both sides of the elbow; a straight
# arm's faint notch is kept whole: test_split_stability.test_a_faint_elbow_notch_is_not_cut).
SLEEVE_ARM = [("line", ((100, 100), (101, 118), 24)), ("line", ((101, 118), (103, 134), 12)),
              ("line", ((103, 134), (130, 220), 16))]


def _draw(shapes):
    m = np.zeros((240, 320), np.uint8)
    parts = []
    for kind, args in shapes:
        p = np.zeros_like(m)
        if kind == "ellipse":
            cv2.ellipse(p, *args, 0, 0, 360, 1, -1)
        else:
            cv2.line(p, *args[:2], 1, thickness=args[2])
        parts.append(p > 0)
        m |= p
    # pixels drawn twice go to the later part (as the nearer one would hide the other)
    for i in range(len(parts) - 1):
        for later in parts[i + 1:]:
            parts[i] &= ~later
    return m > 0, parts


def test_delaunay_splits_hand_on_head_hand_to_chin_and_clasped_hands():
    cases = {
        "hand_on_head": [("ellipse", ((100, 100), (30, 40))), ("line", ((125, 80), (230, 160), 18))],
        "hand_to_chin": [("ellipse", ((160, 60), (25, 35))), ("line", ((100, 200), (165, 95), 16))],
        "clasped": [("line", ((60, 60), (160, 180), 16)), ("line", ((260, 60), (160, 180), 16))],
    }
    for name, shapes in cases.items():
        m, truth = _draw(shapes)
        res = split_delaunay(m, config=CFG.separation)
        assert res, (name, res)
        a, b = res
        assert not (a & b).any() and ((a | b) == m).all()
        for t in truth:
            assert _best_match((a, b), t) > 0.8, name


def test_a_single_strip_has_no_neck():
    m = np.zeros((240, 320), np.uint8)
    cv2.line(m, (60, 120), (260, 125), 1, thickness=16)
    res = split_delaunay(m > 0, config=CFG.separation)
    assert not res and "neck" in res.reason


def _regions(frame):
    fg = extract_foreground(frame, config=CFG)
    skin = detect_skin(frame, fg, config=CFG)
    return fg, classify_skin_regions(skin, frame.depth_m, frame.intrinsics, config=CFG)


def test_arms_at_sides_get_the_persons_left_and_right():
    frame, truth = person_frame(arms="sides", dist_m=2.2)
    fg, regions = _regions(frame)
    sep = separate_regions(regions, midline_x_px=320.0, depth_m=fg.person_depth_m, intrinsics=K, config=CFG)
    assert _iou(sep.head, truth == PartLabel.HEAD) > 0.6  # face + neck; the hair is added in step 6
    # The person's left arm is on the image's right.
    assert _iou(sep.left_lower_arm, truth == PartLabel.LEFT_LOWER_ARM) > 0.9
    assert _iou(sep.right_lower_arm, truth == PartLabel.RIGHT_LOWER_ARM) > 0.9
    assert np.nonzero(sep.left_lower_arm)[1].mean() > 320


def test_hand_on_head_case_3b_gives_head_and_the_right_lower_arm():
    frame, truth = person_frame(arms="hand_on_head", dist_m=2.2)
    fg, regions = _regions(frame)
    assert [r.case for r in regions.regions] == ["two_touching"]
    sep = separate_regions(regions, midline_x_px=320.0, depth_m=fg.person_depth_m, intrinsics=K, config=CFG)
    assert sep.head is not None and sep.right_lower_arm is not None and sep.left_lower_arm is None
    assert _iou(sep.right_lower_arm, truth == PartLabel.RIGHT_LOWER_ARM) > 0.65
    assert any("3b" in n for n in sep.notes)


def test_case_4_applies_the_delaunay_split_twice():
    m, truth = _draw([("ellipse", ((160, 70), (28, 38))), ("line", ((60, 200), (150, 95), 16)),
                      ("line", ((260, 200), (170, 95), 16))])
    region = SkinRegion(m, int(m.sum()), 0.0, 0.5, 2.0, Box(0, 0, 320, 240), "all_three")
    sep = separate_regions(SkinRegions(m, (region,)), midline_x_px=160.0, depth_m=2.0, intrinsics=K, config=CFG)
    assert sep.head is not None and sep.left_lower_arm is not None and sep.right_lower_arm is not None
    assert _iou(sep.head, truth[0]) > 0.8
    assert _iou(sep.right_lower_arm, truth[1]) > 0.8  # image left = person's right
    assert _iou(sep.left_lower_arm, truth[2]) > 0.8


def test_far_crossed_forearms_classed_as_one_lower_arm_are_split_across_the_midline():
    # At 3.3 m two crossed forearms are no bigger than one bare forearm (Table I says Case 2);
    # lying across the body with no other lower arm in view they are Case 3a.
    m = np.zeros((240, 320), np.uint8)
    cv2.line(m, (130, 130), (190, 118), 1, 8)
    cv2.line(m, (130, 118), (190, 130), 1, 8)
    m = m > 0
    region = SkinRegion(m, int(m.sum()), 0.0, 0.9, 3.3, Box(120, 110, 200, 140), "lower_arm")
    sep = separate_regions(SkinRegions(m, (region,)), midline_x_px=160.0, depth_m=3.3, intrinsics=K, config=CFG)
    assert sep.left_lower_arm is not None and sep.right_lower_arm is not None
    assert any("crossed" in n for n in sep.notes)
    # A forearm hanging at one side (not across the midline) stays one lower arm.
    h = np.zeros((240, 320), bool)
    h[100:180, 100:110] = True
    region = SkinRegion(h, int(h.sum()), 0.0, 0.99, 3.3, Box(100, 100, 110, 180), "lower_arm")
    sep = separate_regions(SkinRegions(h, (region,)), midline_x_px=160.0, depth_m=3.3, intrinsics=K, config=CFG)
    assert sep.right_lower_arm is not None and sep.left_lower_arm is None


def test_case_3a_forearms_crossing_at_an_angle_are_split_into_whole_strips():
    # Two forearms crossing at ~30 deg (an X): the paper's major-axis cut halves both; the
    # strip split returns each forearm whole. 2.0 m: a 0.075 m forearm is ~20 px wide.
    m, truth = _draw([("line", ((60, 100), (260, 150), 18)), ("line", ((60, 150), (260, 100), 18))])
    truth = [truth[0] | truth[1] & False, truth[1]]  # the later strip is in front where they cross
    from woz_console.perception.forearm_strips import split_crossed
    px_per_m = K.fx / 2.0
    a, b = split_crossed(m, px_per_m, config=CFG.separation)
    assert not (a & b).any() and ((a | b) == m).all()
    for t in truth:
        assert _best_match((a, b), t) > 0.8
    # ... which the major axis does not do (the test can fail).
    a0, b0 = split_major_axis(m)
    assert max(_best_match((a0, b0), t) for t in truth) < 0.7
    # Two forearms stacked in parallel come out as the two strips, as with the major axis.
    s, strips = _draw([("line", ((60, 100), (260, 104), 18)), ("line", ((60, 120), (260, 124), 18))])
    a, b = split_crossed(s, px_per_m, config=CFG.separation)
    for t in strips:
        assert _best_match((a, b), t) > 0.85


def test_case_1_region_broader_than_any_head_is_separated_as_3b():
    # A hand laid on the head with the forearm foreshortened (Fig. 4b at 2.6 m): face + hand in
    # one region that can pass eqs. (1)-(3), but 0.3 m broad -- no head skin region is.
    m, truth = _draw([("ellipse", ((160, 120), (20, 32))), ("line", ((110, 96), (150, 92), 14)),
                      ("line", ((110, 96), (112, 130), 14))])
    arm = truth[1] | truth[2]
    z = 2.6
    region = SkinRegion(m, int(m.sum()), 0.0, 0.6, z, Box(0, 0, 320, 240), "head")
    sep = separate_regions(SkinRegions(m, (region,)), midline_x_px=160.0, depth_m=z, intrinsics=K, config=CFG,
                           expected_head_px=(160.0, 120.0))
    assert any("larger than a head" in n for n in sep.notes)
    assert _iou(sep.head, truth[0]) > 0.8
    assert sep.right_lower_arm is not None and _iou(sep.right_lower_arm, arm) > 0.7
    # A head alone (0.16 x 0.3 m at this depth) stays the head.
    h, (face,) = _draw([("ellipse", ((160, 120), (16, 30)))])
    region = SkinRegion(h, int(h.sum()), 0.0, 0.6, z, Box(0, 0, 320, 240), "head")
    sep = separate_regions(SkinRegions(h, (region,)), midline_x_px=160.0, depth_m=z, intrinsics=K, config=CFG,
                           expected_head_px=(160.0, 120.0))
    assert _iou(sep.head, face) == 1.0 and sep.left_lower_arm is None and sep.right_lower_arm is None


def test_skin_coloured_knees_do_not_displace_the_lower_arms():
    # Start pose with bare knees (or skin-coloured trousers): besides the head and the two
    # hanging forearms (Table I Case 2), two round head-like regions low between them, larger
    # than a forearm. The lower arms are the Case 2 regions, not the bigger knees.
    H, W = 480, 640
    z = 2.0

    def region(x0, y0, x1, y1, case, ellipse=False):
        m = np.zeros((H, W), bool)
        if ellipse:
            mm = np.zeros((H, W), np.uint8)
            cv2.ellipse(mm, ((x0 + x1) // 2, (y0 + y1) // 2), ((x1 - x0) // 2, (y1 - y0) // 2), 0, 0, 360, 1, -1)
            m = mm > 0
        else:
            m[y0:y1, x0:x1] = True
        return SkinRegion(m, int(m.sum()), 0.0, 0.9, z, Box(x0, y0, x1, y1), case)

    head = region(300, 80, 340, 150, "head", ellipse=True)
    right_arm = region(250, 260, 262, 360, "lower_arm")
    left_arm = region(378, 260, 390, 360, "lower_arm")
    knee_r = region(280, 380, 318, 460, "head", ellipse=True)
    knee_l = region(322, 380, 360, 460, "head", ellipse=True)
    regions = SkinRegions(head.mask | right_arm.mask | left_arm.mask | knee_r.mask | knee_l.mask,
                          (knee_r, knee_l, head, right_arm, left_arm))
    out = separate_regions(regions, midline_x_px=320.0, depth_m=z, intrinsics=K, config=CFG,
                           expected_head_px=(320.0, 115.0))
    assert out.head is not None and (out.head == head.mask).all()
    assert out.left_lower_arm is not None and (out.left_lower_arm == left_arm.mask).all()
    assert out.right_lower_arm is not None and (out.right_lower_arm == right_arm.mask).all()


def test_crossed_forearms_stacked_in_parallel_get_left_and_right_from_who_holds_each_end():
    # Forearms crossed in front and stacked (Fig. 4d at 2 m): the right forearm on top runs from
    # its elbow (image left) up to its hand past the left elbow (image right); the left one below
    # runs the other way, its hand past the right elbow. Together hardly thicker than one strip,
    # so the cut is the paper's major axis, and both pieces span nearly the whole region: the
    # box-centre rule swapped these two (the session-2 rule); who holds the two ends does not.
    for shapes in ([("line", ((110, 100), (262, 92), 10)), ("line", ((58, 112), (210, 104), 10))],
                   [("line", ((110, 102), (262, 96), 9)), ("line", ((58, 110), (210, 104), 9))],
                   [("line", ((100, 98), (262, 98), 10)), ("line", ((58, 108), (220, 108), 10))]):
        m, (right, left) = _draw(shapes)
        region = SkinRegion(m, int(m.sum()), 0.0, 0.97, 2.0, Box(50, 80, 270, 125), "crossed_arms")
        sep = separate_regions(SkinRegions(m, (region,)), midline_x_px=160.0, depth_m=2.0, intrinsics=K,
                               config=CFG)
        r, l = sep.right_lower_arm, sep.left_lower_arm
        assert r is not None and l is not None
        assert (r & right).sum() > (r & left).sum()
        assert (l & left).sum() > (l & right).sum()


def test_upper_arm_skin_below_a_short_sleeve_is_cut_off_at_the_elbow():
    # Arm hanging at the person's right side at 2 m, bent a little: the bare upper arm below a
    # short sleeve (~0.1 m) and the forearm are one skin region (Table I: a lower arm). The
    # lower arm is the forearm; the piece above the elbow's notch is the upper arm's.
    m, (upper, neck, fore) = _draw(SLEEVE_ARM)
    fore = fore | neck
    region = SkinRegion(m, int(m.sum()), 0.0, 0.95, 2.0, Box(85, 85, 150, 240), "lower_arm")
    sep = separate_regions(SkinRegions(m, (region,)), midline_x_px=200.0, depth_m=2.0, intrinsics=K, config=CFG)
    assert sep.right_lower_arm is not None and sep.left_lower_arm is None
    assert _iou(sep.right_lower_arm, fore) > 0.85
    assert (sep.right_lower_arm & upper).sum() < 0.3 * upper.sum()
    off = dataclasses.replace(CFG, separation=dataclasses.replace(CFG.separation, upper_arm_trim=False))
    sep = separate_regions(SkinRegions(m, (region,)), midline_x_px=200.0, depth_m=2.0, intrinsics=K, config=off)
    assert (sep.right_lower_arm == m).all()  # the paper's Case 2: the whole region
    # A forearm with its hand (the wrist narrower, at the far end from the elbow) keeps its hand.
    h, (f, hand) = _draw([("line", ((100, 100), (112, 190), 15)), ("ellipse", ((114, 205), (11, 17)))])
    region = SkinRegion(h, int(h.sum()), 0.0, 0.95, 2.0, Box(85, 85, 150, 240), "lower_arm")
    sep = separate_regions(SkinRegions(h, (region,)), midline_x_px=200.0, depth_m=2.0, intrinsics=K, config=CFG)
    assert sep.right_lower_arm is not None and (sep.right_lower_arm & hand).sum() > 0.9 * hand.sum()


def test_closed_form_pca_line_is_the_covariance_major_eigenvector():
    from woz_console.perception.forearm_strips import _pca_line
    rng = np.random.default_rng(3)
    for angle in (0.0, 0.4, 1.2, 2.0, 3.0):
        t = rng.uniform(-40, 40, 500)
        xs = 100 + t * np.cos(angle) + rng.normal(0, 3, 500)
        ys = 80 + t * np.sin(angle) + rng.normal(0, 3, 500)
        c, u = _pca_line(xs, ys)
        evals, evecs = np.linalg.eigh(np.cov(np.stack([xs - xs.mean(), ys - ys.mean()])))
        ref = evecs[:, int(np.argmax(evals))]
        assert np.allclose(c, [xs.mean(), ys.mean()])
        assert abs(float(u @ ref)) > 1 - 1e-9 and abs(np.hypot(*u) - 1) < 1e-12


def test_delaunay_helpers_match_their_plain_formulations():
    from scipy.sparse import csr_matrix
    from woz_console.perception.delaunay_split import _subtree_sums, _symmetric_csr
    rng = np.random.default_rng(5)
    m = 40
    parent_of = {k: int(rng.integers(0, k)) for k in range(1, m)}  # a random tree on 0..m-1
    ii = np.array([min(k, p) for k, p in parent_of.items()])
    nn = np.array([max(k, p) for k, p in parent_of.items()])
    rows, cols = np.concatenate([ii, nn]), np.concatenate([nn, ii])
    w = rng.uniform(0.5, 3.0, rows.size)
    g = _symmetric_csr(rows, cols, w, m)
    ref = csr_matrix((w, (rows, cols)), shape=(m, m))
    assert np.array_equal(g.indptr, ref.indptr) and np.array_equal(g.indices, ref.indices)
    assert np.array_equal(g.data, ref.data)
    from scipy.sparse.csgraph import breadth_first_order
    order, parent = breadth_first_order(g, 0, directed=False, return_predecessors=True)
    areas = rng.integers(1, 200, m) * 0.5
    sub = np.zeros(m)
    sub[order] = areas[order]
    for node in order[::-1]:
        if parent[node] >= 0:
            sub[parent[node]] += sub[node]
    got = _subtree_sums(order.tolist(), parent.tolist(), areas.tolist(), m)
    assert np.array_equal(got, sub)
    assert got[0] == areas.sum()


def _random_link_graph(rng, m, extra_links=0):
    """A random tree on m nodes (shuffled labels) plus extra_links links closing cycles: (ii < nn, w)."""
    perm = rng.permutation(m)
    pairs = {tuple(sorted((int(perm[k]), int(perm[rng.integers(0, k)])))) for k in range(1, m)}
    while extra_links:
        a, b = sorted(int(v) for v in rng.choice(m, 2, replace=False))
        if (a, b) not in pairs:
            pairs.add((a, b))
            extra_links -= 1
    pairs = sorted(pairs, key=lambda _: rng.random())
    ii, nn = np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])
    return ii, nn, rng.uniform(0.5, 3.0, ii.size) + 1e-6


def test_forest_walks_are_scipys_dijkstra_and_bfs_on_trees_and_defer_on_cycles():
    from woz_console.perception.delaunay_split import _forest_walks, _graph_walks
    rng = np.random.default_rng(11)
    for trial in range(60):
        m = int(rng.integers(5, 120))
        inside = np.ones(m, bool)
        ii, nn, w = _random_link_graph(rng, m)
        got, ref = _forest_walks(ii, nn, w, m, inside), _graph_walks(ii, nn, w, m, inside)
        assert got is not None
        a, path, order, parent = got
        assert a == ref[0] and path == ref[1] and order == ref[2] and parent == ref[3], trial
        # a cycle anywhere the walks reach: left to scipy
        ii2, nn2, w2 = _random_link_graph(rng, m, extra_links=1)
        assert _forest_walks(ii2, nn2, w2, m, inside) is None
    # the first inside node cut off from most others (its own little tree): left to scipy
    ii, nn, w = np.array([0, 2, 3, 4]), np.array([1, 3, 4, 5]), np.ones(4)
    assert _forest_walks(ii, nn, w, 6, np.ones(6, bool)) is None
    assert _graph_walks(ii, nn, w, 6, np.ones(6, bool))[0] in (2, 5)


def test_delaunay_split_is_the_same_with_the_forest_walks_or_scipys(monkeypatch):
    import woz_console.perception.delaunay_split as ds
    rng = np.random.default_rng(4)
    cfg = CFG.separation
    n_split = 0
    for trial in range(40):
        m = np.zeros((120, 160), np.uint8)
        for _ in range(int(rng.integers(2, 4))):  # touching blobs with necks between them
            c = (int(rng.integers(40, 120)), int(rng.integers(30, 90)))
            ax = (int(rng.integers(8, 30)), int(rng.integers(5, 14)))
            cv2.ellipse(m, c, ax, float(rng.uniform(0, 180)), 0, 360, 1, -1)
        mask = m.astype(bool)
        outline = ds._outline(mask, cfg)
        if not outline:
            continue
        for even in (False, True):
            fast = ds._split_outline(mask, outline, cfg, even=even)
            with monkeypatch.context() as mp:
                mp.setattr(ds, "_forest_walks", lambda *a: None)
                slow = ds._split_outline(mask, outline, cfg, even=even)
            assert bool(fast) == bool(slow), trial
            if fast:
                n_split += 1
                assert np.array_equal(fast[0], slow[0]) and np.array_equal(fast[1], slow[1]), trial
            else:
                assert fast.reason == slow.reason
    assert n_split >= 10


def test_upper_arm_trim_works_on_the_region_wherever_it_lies_in_the_frame():
    # The trim is cut on the region's bounding box: the same arm moved across the frame is cut
    # the same (moved) way, and the no-neck shortcut agrees with the full Delaunay split.
    from woz_console.perception.delaunay_split import _outline
    from woz_console.perception.elbow_trim import trim_upper_arm_skin
    drawn, _ = _draw(SLEEVE_ARM)
    m = np.zeros((480, 640), bool)
    m[:240, :320] = drawn
    cfg = CFG.separation
    px_per_m = K.fx / 2.0
    base = trim_upper_arm_skin(m, 200.0, px_per_m, cfg)
    assert 0 < base.sum() < m.sum() and not (base & ~m).any()  # cut off
    for dx, dy in ((150, 40), (-80, -80), (490, 240)):
        moved = np.roll(np.roll(m, dy, axis=0), dx, axis=1)
        got = trim_upper_arm_skin(moved, 200.0 + dx, px_per_m, cfg)
        assert np.array_equal(got, np.roll(np.roll(base, dy, axis=0), dx, axis=1))
    bar = np.zeros_like(m)
    cv2.line(bar.view(np.uint8), (100, 100), (110, 200), 1, thickness=16)
    outline = _outline(bar, cfg)
    assert outline and outline.max_neck_concavity() < cfg.min_neck_concavity
    assert not split_delaunay(bar, config=dataclasses.replace(cfg, min_side_fraction=cfg.upper_arm_min_side_fraction))
    assert trim_upper_arm_skin(bar, 200.0, px_per_m, cfg) is bar


def test_upper_arm_trim_triangulates_only_with_a_neck_near_the_elbow(monkeypatch):
    # The elbow-end shortcut (no two outline points within upper_arm_neck_reach_m of the elbow
    # end turn inwards enough for a neck) gives what the full Delaunay path gives, and skips
    # the triangulation for a forearm whose only neck is its wrist.
    import woz_console.perception.elbow_trim as sep_mod
    cfg = CFG.separation
    unbounded = dataclasses.replace(cfg, upper_arm_neck_reach_m=1e3)
    px_per_m = K.fx / 2.0
    shapes = {
        "short sleeve": SLEEVE_ARM,
        "hand at the wrist": [("line", ((100, 100), (112, 190), 15)), ("line", ((112, 190), (113, 197), 8)),
                              ("ellipse", ((114, 210), (12, 16)))],
        "hand across": [("line", ((60, 100), (170, 120), 15)), ("ellipse", ((185, 122), (17, 10)))],
        "bent sleeve": [("line", ((90, 90), (110, 125), 22)), ("line", ((112, 130), (190, 150), 16))],
    }
    calls = []
    real = sep_mod._split_outline
    monkeypatch.setattr(sep_mod, "_split_outline", lambda *a, **k: calls.append(1) or real(*a, **k))
    for name, drawn in shapes.items():
        m, _ = _draw(drawn)
        for mid in (200.0, 20.0):
            calls.clear()
            fast = sep_mod.trim_upper_arm_skin(m, mid, px_per_m, cfg)
            n_fast = len(calls)
            full = sep_mod.trim_upper_arm_skin(m, mid, px_per_m, unbounded)
            assert np.array_equal(fast, full), name
            if name == "short sleeve" and mid == 200.0:
                assert fast.sum() < m.sum()  # still cut
            if name == "hand at the wrist" and mid == 200.0:
                assert n_fast == 0 and len(calls) == 1  # the wrist is too far from the elbow


def test_strip_fit_histogram_and_min_area_rect_match_their_plain_formulations(monkeypatch):
    # split_crossed's Hough histogram (cv2.calcHist on 16-bit bin numbers) gives bincount's
    # strip; _too_big_for_a_head's rectangle from the outer outlines is minAreaRect of all pixels.
    import woz_console.perception.forearm_strips as strips_mod
    import woz_console.perception.separation as sep_mod
    rng = np.random.default_rng(11)
    angles = np.deg2rad(np.arange(0.0, 180.0, 3.0))
    for _ in range(20):
        n = int(rng.integers(50, 3000))
        xs = rng.integers(0, 300, n) - 150.4
        ys = rng.integers(0, 120, n) - 60.6
        hw = float(rng.uniform(1.5, 12.0))
        c, u, inl = strips_mod._strip_fit(xs, ys, hw, angles)
        # the plain formulation: int64 bins and np.bincount
        d = np.multiply.outer(-np.sin(angles), xs) + np.multiply.outer(np.cos(angles), ys)
        bins = (d - np.floor(d.min())).astype(int)
        n_bins, w = int(bins.max()) + 1, max(1, int(round(2 * hw)))
        flat = bins + (np.arange(len(angles)) * (n_bins + w))[:, None]
        hist = np.bincount(flat.ravel(), minlength=len(angles) * (n_bins + w)).reshape(len(angles), -1)
        csum = np.cumsum(hist, axis=1)
        k, b = np.unravel_index(int(np.argmax(csum[:, w:] - csum[:, :-w])), (len(angles), csum.shape[1] - w))
        ref_c, ref_u = strips_mod._pca_line(xs[(bins[k] > b) & (bins[k] <= b + w)], ys[(bins[k] > b) & (bins[k] <= b + w)])
        assert np.array_equal(c, ref_c) and np.array_equal(u, ref_u)
    cfg = CFG.separation
    for _ in range(200):
        m = np.zeros((120, 160), np.uint8)
        for _ in range(int(rng.integers(1, 4))):
            cv2.ellipse(m, (int(rng.integers(20, 140)), int(rng.integers(20, 100))),
                        (int(rng.integers(2, 40)), int(rng.integers(1, 25))), float(rng.uniform(0, 180)), 0, 360, 1, -1)
        pts = cv2.findNonZero(m)
        if pts is None or len(pts) < 5:
            continue
        short, long_ = sorted(cv2.minAreaRect(pts)[1])
        for ppm in (200.0, 400.0):
            plain = short > cfg.head_max_breadth_m * ppm or long_ > cfg.head_max_length_m * ppm
            assert sep_mod._too_big_for_a_head(m > 0, ppm, cfg) == plain
        x, y, w, h = cv2.boundingRect(m)
        contours, _ = cv2.findContours(m[y:y + h, x:x + w].copy(), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        assert sorted(cv2.minAreaRect(np.concatenate(contours))[1]) == [short, long_]


def test_bounding_boxes_remembered_within_a_separation_are_the_masks_own():
    # RectCache: a remembered box is the mask's cv2.boundingRect (pieces pasted from crops,
    # region boxes primed only when they are the mask's box).
    from woz_console.perception.delaunay_split import RectCache
    from woz_console.perception.separation import _remember_region_rect
    drawn, _ = _draw([("ellipse", ((160, 60), (20, 26))), ("line", ((170, 80), (200, 170), 16))])
    m = np.zeros((480, 640), bool)
    m[100:340, 200:520] = drawn
    rects = RectCache()
    res = split_delaunay(m, config=CFG.separation, rects=rects)
    assert res and all(id(p) in rects._boxes for p in res)
    for piece in res:
        assert rects.rect(piece) == cv2.boundingRect(piece.view(np.uint8))
    x, y, w, h = cv2.boundingRect(m.view(np.uint8))
    rects = RectCache()
    n = int(m.sum())
    _remember_region_rect(m, Box(x - 1, y, x + w, y + h), n, rects)  # not the mask's box: not remembered
    assert id(m) not in rects._boxes and rects.rect(m) == (x, y, w, h)
    other = m.copy()
    _remember_region_rect(other, Box(x, y, x + w, y + h), n, rects)
    assert id(other) in rects._boxes and rects.rect(other) == (x, y, w, h)
    # a box holding only part of the region's N_i pixels (it has more outside): not remembered
    third = m.copy()
    third[5, 5] = True
    _remember_region_rect(third, Box(x, y, x + w, y + h), n + 1, rects)
    assert id(third) not in rects._boxes and rects.rect(third) == cv2.boundingRect(third.view(np.uint8))


def test_outline_roll_is_np_roll():
    from woz_console.perception.delaunay_split import _roll_rows
    rng = np.random.default_rng(2)
    for n in (1, 2, 3, 8, 50):
        a = rng.random((n, 2))
        for k in (-60, -9, -3, -1, 0, 1, 3, 9, 60):
            assert np.array_equal(_roll_rows(a, k), np.roll(a, k, axis=0)), (n, k)
