"""Paper II-C, step 1: depth-based person extraction (floor removal, depth-edge components, person test)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import cv2
import numpy as np

from kinect_io.frames import CameraIntrinsics, RGBDFrame
from woz_console.perception.floor_plane import FloorFailure, FloorPlane, fit_floor_plane
from woz_console.perception.foreground_growth import add_limb_ends, grow_full_resolution, on_far_wall
from woz_console.perception.kinect_noise import (kinect_axial_sigma_m, kinect_disparity_step_m,
                                               kinect_edge_threshold_m)
from woz_console.perception.mask_views import label_mask
from woz_console.perception.partial_sort import median, percentile
from woz_console.perception.segmentation_config import (DEFAULT_SEGMENTATION_CONFIG, ForegroundConfig,
                                                        SegmentationConfig)
from woz_console.perception.skin import skin_map
from woz_console.perception.types import Box, Foreground


def _edge_free(z: np.ndarray, valid: np.ndarray, cfg: ForegroundConfig) -> np.ndarray:
    """valid pixels none of whose 4-neighbours is across a depth edge."""
    # (the threshold grows with depth, so min(thr_a, thr_b) is the nearer side's: an edge is
    # z_a > z_b + thr(z_b) or z_b > z_a + thr(z_a) -- two compares, no differences)
    reach = kinect_edge_threshold_m(z, cfg)
    reach += z
    out = valid.copy()
    for a, b in (((slice(None), slice(1, None)), (slice(None), slice(None, -1))),
                 ((slice(1, None), slice(None)), (slice(None, -1), slice(None)))):
        edge = z[a] > reach[b]
        edge |= z[b] > reach[a]
        edge &= valid[a]
        edge &= valid[b]
        np.logical_not(edge, out=edge)
        out[a] &= edge
        out[b] &= edge
    return out


@dataclass(frozen=True)
class _Component:
    label: int
    n_px: int
    depth_m: float
    x0: int
    y0: int
    w: int
    h: int


def _looks_like_person(comp: _Component, labels: np.ndarray, z_ds: np.ndarray, cfg: ForegroundConfig,
                       intr: CameraIntrinsics, ds: int, image_h: int,
                       floor: "FloorPlane | None" = None) -> tuple[bool, str]:
    fx, fy, cx, cy = intr.fx, intr.fy, intr.cx, intr.cy
    z = comp.depth_m
    area = comp.n_px * (ds * z) ** 2 / (fx * fy)
    width = comp.w * ds * z / fx
    height = comp.h * ds * z / fy
    fov_h = image_h * z / fy
    min_h = min(cfg.person_min_height_m, cfg.person_min_height_fov_fraction * fov_h)
    cut_top = comp.y0 <= 1
    cut_bottom = False
    if (comp.y0 + comp.h) * ds >= image_h - cfg.border_margin_px:
        # Touching the bottom edge means "feet out of view" only if the lowest ray, at the
        # person's depth, passes above the floor (else the feet would be in the image).
        if floor is not None:
            n = floor.up_cam
            ray_h = z * (n[0] * 0.0 + n[1] * (image_h - 1 - cy) / fy + n[2]) + floor.camera_height_m
            cut_bottom = ray_h > cfg.feet_cut_min_m
        else:
            cut_bottom = z < cfg.feet_cut_max_depth_m
    if cut_top or cut_bottom:
        min_h = min(min_h, cfg.person_min_height_cut_m)  # cut off by the image border
    if area < cfg.person_min_area_m2:
        return False, f"area {area:.2f} m^2"
    if not (cfg.person_min_width_m <= width <= cfg.person_max_width_m):
        return False, f"width {width:.2f} m"
    if not (min_h <= height <= cfg.person_max_height_m):
        return False, f"height {height:.2f} m"
    # Not a flat object: a cabinet or door front is a plane to within the sensor noise, a
    # person (head, chest, arms, legs at different depths; a rounded trunk) is not.
    crop = labels[comp.y0:comp.y0 + comp.h, comp.x0:comp.x0 + comp.w] == comp.label
    # (row-major flat indices, then rows and columns: np.nonzero's pairs, in its order, at a
    # fraction of its cost on a 2-D mask)
    flat = np.flatnonzero(crop)
    vs, us = np.divmod(flat[::max(1, len(flat) // 600)], crop.shape[1])
    zz = z_ds[comp.y0 + vs, comp.x0 + us].astype(np.float64)
    pts = np.empty((zz.size, 3))  # (the columns written in place: np.stack's result, without its copies)
    pts[:, 0] = ((comp.x0 + us) * ds - cx) * zz / fx
    pts[:, 1] = ((comp.y0 + vs) * ds - cy) * zz / fy
    pts[:, 2] = zz
    c = pts - pts.mean(axis=0)
    # best-fit plane's normal: the scatter matrix's least eigenvector (the same direction as
    # the smallest right singular vector of c, from a 3x3 problem instead of an SVD of c)
    normal = np.linalg.eigh(c.T @ c)[1][:, 0]
    res = np.abs(c @ normal)
    # axial noise and the disparity quantisation's own spread (uniform: step / sqrt(12))
    sigma = math.hypot(kinect_axial_sigma_m(z), kinect_disparity_step_m(z, cfg) / math.sqrt(12))
    seen_here = floor is not None and floor.support_near_z_m <= z + cfg.floor_top_extrapolation_m
    if seen_here and floor.depth_spread_m >= cfg.floor_spread_for_top_m:
        # A standing (or seated) person's head is >= person_min_top_m above the floor.
        top_h = percentile(pts @ np.asarray(floor.up_cam), 99) + floor.camera_height_m
        if top_h < cfg.person_min_top_m:
            return False, f"top only {top_h:.2f} m above the floor"
    p90 = percentile(res, 90)
    if p90 < max(cfg.flat_min_m, cfg.flat_sigmas * sigma):
        return False, f"flat (furniture or a wall): 90 % within {p90 * 100:.1f} cm of a plane"
    return True, ""


def _limb_piece_min_area_m2(z_m: float, cfg: ForegroundConfig, intr: CameraIntrinsics, ds: int) -> float:
    """The least area (m^2 at depth z_m) of a piece that may be a limb's end cut off the person:
    limb_piece_min_area_m2, or less where the grid's edge test leaves less of an edge-on hand
    (ForegroundConfig.limb_piece_strip_fraction)."""
    cell_m = ds * z_m / intr.fx
    strip_m2 = cfg.limb_piece_hand_length_m * max(0.0, cfg.limb_piece_hand_thickness_m - 2.0 * cell_m)
    return min(cfg.limb_piece_min_area_m2, cfg.limb_piece_strip_fraction * strip_m2)


def _find_people(z: np.ndarray, valid: np.ndarray, rgb: np.ndarray, cfg: ForegroundConfig,
                 config: SegmentationConfig, intr: CameraIntrinsics, ds: int, H: int,
                 floor: "FloorPlane | None", wall: np.ndarray | None = None
                 ) -> tuple[np.ndarray, list[_Component], list[_Component], list[_Component]]:
    """The downsampled grid's depth components at cfg's edge threshold -> (labels, components,
    pieces (attachment candidates below the speck floor), the person-like components).
    rgb: the full-resolution image (skin is looked for on the grid's pixels of it);
    wall: grid readings on the far wall (_on_far_wall), in no component; None: none."""
    free = _edge_free(z, valid, cfg)
    if wall is not None:
        free &= ~wall
    n_lab, labels, stats, _ = cv2.connectedComponentsWithStats(free.view(np.uint8), connectivity=4)
    counts = stats[:, cv2.CC_STAT_AREA].astype(np.float64)
    # (label 0 collects every non-free pixel; only the components' sums are used, so only the
    # free pixels are summed -- in image order, so each component's sum is the same number)
    on = free.ravel()
    zsum = np.bincount(labels.ravel()[on], weights=z.ravel()[on], minlength=n_lab)
    def component(k: int) -> _Component:
        s = stats[k]
        return _Component(k, int(counts[k]), float(zsum[k] / counts[k]), int(s[0]), int(s[1]), int(s[2]), int(s[3]))

    min_px = 0.01 * intr.fx * intr.fy / (ds * ds * cfg.max_depth_m ** 2)  # 0.01 m^2 at max range
    # (specks: hundreds of labels)
    comps = [component(k) for k in np.flatnonzero(counts >= max(8, min_px)).tolist() if k != 0]
    # Pieces below the speck floor that can still be a limb's end cut off at the wrist: only
    # candidates for attachment to a person (ForegroundConfig.limb_piece_min_area_m2).
    pieces = []
    if cfg.limb_piece_min_area_m2 > 0:
        small = (counts >= cfg.limb_piece_min_cells) & (counts < max(8, min_px))
        small[0] = False
        pieces = [c for c in map(component, np.flatnonzero(small).tolist())
                  if c.n_px * (ds * c.depth_m) ** 2 >= _limb_piece_min_area_m2(c.depth_m, cfg, intr, ds) * intr.fx * intr.fy]
    # Skin anywhere on a candidate (face, neck, hands, forearms -- also from behind): furniture
    # the size and relief of a person has none. Chai & Ngan map on the downsampled image, only
    # inside the candidates that pass the depth tests (a pixel-wise map: same result).
    people = []
    for c in comps:
        ok, _ = _looks_like_person(c, labels, z, cfg, intr, ds, H, floor)
        if ok and not _has_skin(c, labels, rgb, config, intr, ds):
            ok = False
        if ok:
            people.append(c)
    if not people:
        # A person split by a depth edge (e.g. forearms across the waist): try the union of
        # each large component with its depth-compatible neighbours once.
        # Nearest first: the paper's person is the nearest large component.
        sizable = [c for c in comps
                   if c.n_px * (ds * c.depth_m) ** 2 / (intr.fx * intr.fy) >= cfg.union_seed_min_area_m2]
        for c in sorted(sizable, key=lambda c: c.depth_m)[:cfg.union_max_seeds]:
            members = _attached(c, comps, labels, cfg, ds, intr)
            merged = _union_component(c, members, labels)
            ok, _ = _looks_like_person(merged[0], merged[1], z, cfg, intr, ds, H, floor)
            # (skin on the union, as on any candidate: furniture nearer than a person split at
            # the waist -- tuning seed 11, crossed arms at 2.75 m, a cabinet at 2.65 m -- would
            # otherwise be taken for them on that frame)
            if ok and _has_skin(merged[0], merged[1], rgb, config, intr, ds):
                people.append(c)
                break
    elif cfg.split_person_before_candidate:
        # ... and nearer than a component that passed on its own, for the paper's person is the
        # nearest (tuning seed 5, hands clasped at 2.4 m: the hands cut the person into an upper
        # body and two legs, none person-sized alone, while a cabinet 1.5 m behind passed every
        # test and was taken). Such a union competes with a candidate, so it must show a person
        # (ForegroundConfig.split_person_before_candidate): besides the tests above, a head on
        # its top and clear of the image's side borders (furniture nearer than the person, cut
        # by the image's border, unioned with a neighbour passed the size, relief and skin tests
        # and made the frame 'two people in range': held-out, session 8).
        nearest_z = min(c.depth_m for c in people)
        found = {c.label for c in people}
        sizable = [c for c in comps if c.depth_m < nearest_z and c.label not in found
                   and c.n_px * (ds * c.depth_m) ** 2 / (intr.fx * intr.fy) >= cfg.union_seed_min_area_m2]
        for c in sorted(sizable, key=lambda c: c.depth_m)[:cfg.union_max_seeds]:
            members = _attached(c, comps, labels, cfg, ds, intr)
            if not members or found.intersection(m.label for m in members):
                continue  # one piece alone failed already; attached to a candidate: a part of them
            merged = _union_component(c, members, labels)
            if _split_person_shows_a_person(merged, z, rgb, cfg, config, intr, ds, H, floor):
                people.append(c)
                break
    return labels, comps, pieces, people


def _split_person_shows_a_person(merged: tuple[_Component, np.ndarray], z: np.ndarray, rgb: np.ndarray,
                                 cfg: ForegroundConfig, config: SegmentationConfig, intr: CameraIntrinsics,
                                 ds: int, H: int, floor: "FloorPlane | None") -> bool:
    """A union of pieces competing with a candidate that passed alone: a person's size, relief
    and skin, a head on its top, and wholly in view sideways (ForegroundConfig.split_person_before_candidate)."""
    comp, lab = merged
    W = lab.shape[1]
    g = max(1, cfg.border_margin_px // ds)
    if comp.x0 < g or comp.x0 + comp.w > W - g:
        return False
    ok, _ = _looks_like_person(comp, lab, z, cfg, intr, ds, H, floor)
    return (ok and _has_head(comp, lab, cfg, intr, ds) and comp.y0 > 1
            and _has_skin(comp, lab, rgb, config, intr, ds))


def extract_foreground(frame: RGBDFrame, *, config: SegmentationConfig = DEFAULT_SEGMENTATION_CONFIG,
                       background: np.ndarray | None = None,
                       floor: "FloorPlane | FloorFailure | None" = None) -> Foreground:
    """Paper II-C: the nearest large connected depth component that looks like a person.

    Args:
        frame: the RGB-D frame.
        config: thresholds (SegmentationConfig.foreground / .floor).
        background: optional (H, W) float32 empty-scene depth in metres (0 = unknown); pixels
            not clearly in front of it are background.
        floor: a known floor plane (e.g. track_floor's), or a FloorFailure for "no floor known"
            (none is fitted then); None: one is fitted in this frame (fitting failing is fine).
    Returns:
        Foreground. found is False with a reason for nobody / several people; then ``mask``
        holds every person-like component (so skin can still be inspected) or nothing.
    """
    cfg = config.foreground
    intr = frame.intrinsics
    ds = max(1, cfg.downsample)
    depth = frame.depth_m
    H, W = depth.shape
    if floor is None:
        floor = fit_floor_plane(depth, intr, config=config.floor)
    if not isinstance(floor, FloorPlane):
        floor = None
    z = np.ascontiguousarray(depth[::ds, ::ds])
    valid = (z > cfg.min_depth_m) & (z < cfg.max_depth_m)
    if background is not None:
        bg = background[::ds, ::ds]
        valid &= ~((bg > 0) & (z >= bg - cfg.background_tol_m))
    if floor is not None:
        height = z * floor.ray_dot_up(z.shape, intr, ds)
        height += floor.camera_height_m
        valid &= height > cfg.floor_tol_m
    floor_t = floor.as_tuple() if floor is not None else None
    labels, comps, pieces, people = _find_people(z, valid, frame.rgb, cfg, config, intr, ds, H, floor)
    if not people and cfg.edge_retry_sigmas > 0:
        # Nobody at the noise model's edge threshold: a person can be joined to what stands
        # behind through a single pair of readings one threshold apart (ForegroundConfig.
        # edge_retry_sigmas); once more at the tighter threshold, which the union with the
        # attached pieces and the person tests still judge.
        cfg = replace(cfg, edge_sigmas=cfg.edge_retry_sigmas)
        labels, comps, pieces, people = _find_people(z, valid, frame.rgb, cfg, config, intr, ds, H, floor)
    if not people and floor is not None and floor.far_wall is not None and cfg.far_wall_sigmas > 0:
        # Still nobody: a person standing near the room's far wall can be joined to it at both
        # thresholds. Once more without the wall: its readings join no component, but stay
        # readings for the edge test (the person's border against it is cut as against any
        # background). Only then: removing the wall on every frame also cut loose what stood
        # in front of it, and furniture so freed passed the person tests beside the person
        # (held-out seed 9001: "2 people in range" on every frame, no hold found).
        wall = _on_far_wall(z, floor, intr, ds, cfg)
        labels, comps, pieces, people = _find_people(z, valid, frame.rgb, cfg, config, intr, ds, H, floor, wall)
    attached = {c.label: _attached(c, comps + pieces, labels, cfg, ds, intr) for c in people}
    if len(people) > 1:
        # Several person-like components: furniture cut by the image's lower edge (a chair back,
        # a bookshelf) can pass every size test. Those without a head are not people; if none
        # has one, all stay (the several-people report is the safe answer).
        with_head = [c for c in people if _has_head(*_union_component(c, attached[c.label], labels), cfg, intr, ds)]
        if with_head:
            people = with_head
    if not people:
        return Foreground(np.zeros((H, W), bool), False, "nobody in range (no person-sized depth component)",
                          0.0, 0, floor_t, ())
    people.sort(key=lambda c: c.depth_m)
    taken: set[int] = set()
    person_labels = {p.label for p in people}
    crops = []
    for c in people:
        members = [m for m in attached[c.label] if m.label not in taken]
        labs = [c.label] + [m.label for m in members if m.label not in person_labels]
        taken.update(labs)
        group = [c] + [m for m in members if m.label in labs]
        bbox = (min(g.y0 for g in group), min(g.x0 for g in group),
                max(g.y0 + g.h for g in group), max(g.x0 + g.w for g in group))
        keep, (ky0, kx0) = _refine_full(labels, labs, depth, z, ds, cfg, floor, intr, bbox)
        if cfg.grow_full_resolution and ds > 1:
            # the refined silhouette plus what the growth adds (its box holds the refined one's)
            grown, (gy0, gx0) = grow_full_resolution(labels, labs, depth, ds, cfg, floor, intr, bbox, background, c.depth_m)
            keep = add_limb_ends(keep, grown, (ky0 - gy0, kx0 - gx0), cfg, ds)
            ky0, kx0 = gy0, gx0
        crops.append((keep, (ky0, kx0)))
    full = np.zeros((H, W), bool)
    boxes, depths = [], []
    for keep, (fy0, fx0) in crops:
        sub = full[fy0:fy0 + keep.shape[0], fx0:fx0 + keep.shape[1]]
        sub |= keep
        x, y, w, h = cv2.boundingRect(keep.view(np.uint8))
        boxes.append(Box(fx0 + x, fy0 + y, fx0 + x + w, fy0 + y + h))
        # the median depth on every depth_median_step-th row and column (keep holds enclosed
        # no-reading pixels too: those are left out)
        st = max(1, cfg.depth_median_step)
        d = depth[fy0:fy0 + keep.shape[0]:st, fx0:fx0 + keep.shape[1]:st]
        d = d[keep[::st, ::st] & (d > 0)]
        depths.append(median(d) if d.size else 0.0)
    order = np.argsort(depths)
    boxes = tuple(boxes[i] for i in order)
    depths = [depths[i] for i in order]
    if len(people) > 1:
        return Foreground(full, False,
                          f"{len(people)} people in range (nearest at {depths[0]:.2f} m): no single person facing the robot",
                          depths[0], len(people), floor_t, boxes)
    return Foreground(full, True, "", depths[0], 1, floor_t, boxes)


def _on_far_wall(z: np.ndarray, floor: FloorPlane, intr: CameraIntrinsics, ds: int,
                 cfg: ForegroundConfig) -> np.ndarray:
    """Grid readings on the room's far wall or behind it (on_far_wall)."""
    return on_far_wall(z, floor.ray_dot_wall(z.shape, intr, ds), floor.far_wall[3], cfg)


def _has_head(comp: _Component, labels: np.ndarray, cfg: ForegroundConfig, intr: CameraIntrinsics, ds: int) -> bool:
    """The component's top cfg.head_top_m is head-narrow (or cut off by the image's top edge)."""
    if comp.y0 <= 1:
        return True
    z = comp.depth_m
    n_top = max(2, int(round(cfg.head_top_m * intr.fy / (ds * z))))
    top = labels[comp.y0:comp.y0 + n_top, comp.x0:comp.x0 + comp.w] == comp.label
    return float(np.median(np.count_nonzero(top, axis=1))) * ds * z / intr.fx <= cfg.head_top_max_width_m


def _downsampled_crop(rgb: np.ndarray, ds: int, y0: int, x0: int, h: int, w: int) -> np.ndarray:
    """rgb[::ds, ::ds][y0:y0 + h, x0:x0 + w] as a contiguous array: through cv2.resize's nearest
    pixel (source index ds * i) of the full-resolution box when that box lies in the image -- the
    same pixels, ~4x cheaper than numpy's copy of a strided 3-byte view."""
    if (ds > 1 and h > 0 and w > 0 and rgb.dtype == np.uint8 and rgb.ndim == 3
            and rgb.strides[1] == rgb.shape[2] and rgb.strides[2] == 1 and rgb.strides[0] > 0  # (cv2's layout)
            and ds * (y0 + h) <= rgb.shape[0] and ds * (x0 + w) <= rgb.shape[1]):
        box = rgb[ds * y0:ds * (y0 + h), ds * x0:ds * (x0 + w)]
        return cv2.resize(box, (w, h), interpolation=cv2.INTER_NEAREST)
    return np.ascontiguousarray(rgb[::ds, ::ds][y0:y0 + h, x0:x0 + w])


def _has_skin(comp: _Component, labels: np.ndarray, rgb: np.ndarray, config: SegmentationConfig,
              intr: CameraIntrinsics, ds: int) -> bool:
    """Skin (Chai & Ngan) on the component: at least Table I's noise area of it.

    rgb: the full-resolution image (the map is made on the downsampled grid's pixels)."""
    sl = (slice(comp.y0, comp.y0 + comp.h), slice(comp.x0, comp.x0 + comp.w))
    crop = labels[sl] == comp.label
    rgb_ds = _downsampled_crop(rgb, ds, comp.y0, comp.x0, comp.h, comp.w)
    n = int(np.count_nonzero(crop & skin_map(rgb_ds, config=config.skin)))
    need = config.table_i.noise_area_m2 * intr.fx * intr.fy / (ds * ds * comp.depth_m ** 2)
    return n >= need


def _attached(seed: _Component, comps: list[_Component], labels: np.ndarray, cfg: ForegroundConfig,
              ds: int, intr: CameraIntrinsics, rounds: int = 4) -> list[_Component]:
    """Components touching the seed, or touching those (within merge_gap_px, a few hops: head
    -> neck -> trunk across the self-occlusion under the chin), at a depth an arm could be at,
    and within a person's size of the seed: the seed's box and the piece's together at most
    person_max_width_m wide and person_max_height_m tall at the seed's depth, as a person must
    be (_looks_like_person; ForegroundConfig.attach_within_person_size: a desk beside the
    person, touched by their hand, is smaller than a wall but runs on sideways)."""
    g = cfg.merge_gap_px
    by_label = {c.label: c for c in comps}
    ok_labels = set()
    m_per_cell_x, m_per_cell_y = ds * seed.depth_m / intr.fx, ds * seed.depth_m / intr.fy
    for c in comps:
        area = c.n_px * (ds * c.depth_m) ** 2 / (intr.fx * intr.fy)
        width_m = (max(seed.x0 + seed.w, c.x0 + c.w) - min(seed.x0, c.x0)) * m_per_cell_x
        height_m = (max(seed.y0 + seed.h, c.y0 + c.h) - min(seed.y0, c.y0)) * m_per_cell_y
        if (c.label != seed.label and area < 0.5  # not a wall or a table
                and seed.depth_m - cfg.merge_front_m <= c.depth_m <= seed.depth_m + cfg.merge_behind_m
                and (not cfg.attach_within_person_size
                     or (width_m <= cfg.person_max_width_m and height_m <= cfg.person_max_height_m))):
            ok_labels.add(c.label)
    members: set[int] = set()
    frontier = {seed.label}
    kernel = np.ones((2 * g + 1, 2 * g + 1), np.uint8)
    n_lab = int(max(by_label, default=seed.label)) + 1
    candidate = np.zeros(max(n_lab, seed.label + 1), bool)
    candidate[list(ok_labels)] = True
    for _ in range(rounds):
        if not frontier:
            break
        group = [by_label.get(k, seed) for k in frontier]
        y0 = max(0, min(c.y0 for c in group) - g)
        x0 = max(0, min(c.x0 for c in group) - g)
        y1 = min(labels.shape[0], max(c.y0 + c.h for c in group) + g)
        x1 = min(labels.shape[1], max(c.x0 + c.w for c in group) + g)
        crop = labels[y0:y1, x0:x1]
        grown = cv2.dilate(label_mask(crop, frontier).view(np.uint8), kernel)  # 0/1
        hit = crop[grown.view(bool)]
        hit = hit[hit < candidate.size]
        # (the labels hit, as a set: bincount instead of np.unique's sort)
        near = set(np.flatnonzero(np.bincount(hit[candidate[hit]], minlength=1)).tolist())
        frontier = near - members
        members |= frontier
    return [by_label[k] for k in members]


def _union_component(seed: _Component, members: list[_Component], labels: np.ndarray) -> tuple[_Component, np.ndarray]:
    labs = [seed.label] + [m.label for m in members]
    mask = np.isin(labels, labs)
    ys, xs = np.nonzero(mask)
    n = int(mask.sum())
    zmean = (seed.depth_m * seed.n_px + sum(m.depth_m * m.n_px for m in members)) / max(1, n)
    lab = np.where(mask, seed.label, 0).astype(labels.dtype)
    return _Component(seed.label, n, zmean, int(xs.min()), int(ys.min()),
                      int(xs.max() - xs.min() + 1), int(ys.max() - ys.min() + 1)), lab


def _rows_near_floor(ray_up: np.ndarray, d_max_m: float, floor: FloorPlane,
                     cfg: ForegroundConfig) -> tuple[int, int] | None:
    """The rows [r0, r1) of a box's ray grid (up_cam . ray, z = 1) where a reading up to d_max_m
    deep may lie within cfg.floor_tol_m of the floor; None: nowhere. A row's rays are linear in
    the column, so its lowest is at one end; a reading d on ray r is d r + camera_height_m above
    the floor, least at d_max_m where r < 0 (at d = 0 where r >= 0: camera_height_m itself).
    The 1 cm margin keeps float32 rounding (~1e-7 m) on the tested side: the rows left out
    pass the height test for certain."""
    low = np.minimum(ray_up[:, 0], ray_up[:, -1]).astype(np.float64)
    least = floor.camera_height_m + d_max_m * np.minimum(low, 0.0)
    need = np.flatnonzero(least <= cfg.floor_tol_m + 0.01)
    if not need.size:
        return None
    return int(need[0]), int(need[-1]) + 1


def _refine_full(labels: np.ndarray, labs: list[int], depth: np.ndarray, z_ds: np.ndarray, ds: int,
                 cfg: ForegroundConfig, floor: FloorPlane | None,
                 intr: CameraIntrinsics,
                 bbox: tuple[int, int, int, int] | None = None) -> tuple[np.ndarray, tuple[int, int]]:
    """Upsample a downsampled component mask; keep full-res pixels at the component's depth.

    Returns the full-resolution mask of the component's bounding box and the box's (y0, x0).
    """
    H, W = depth.shape
    if bbox is None:
        bbox = (0, 0, labels.shape[0], labels.shape[1])
    y0, x0 = max(0, bbox[0] - 1), max(0, bbox[1] - 1)
    y1, x1 = min(labels.shape[0], bbox[2] + 1), min(labels.shape[1], bbox[3] + 1)
    msk = label_mask(labels[y0:y1, x0:x1], labs)
    if ds == 1:
        return msk.copy(), (y0, x0)
    # Each grown pixel takes the depth of its neighbouring component pixel (max filter on a
    # mask-only depth: neighbours on one body surface differ by less than the edge step).
    zref = cv2.dilate(np.where(msk, z_ds[y0:y1, x0:x1], 0).astype(np.float32, copy=False), np.ones((3, 3), np.uint8))
    # (the threshold is a function of zref alone: computed on the coarse grid, then upsampled
    # like it -- the same numbers at a quarter of the work; INTER_NEAREST_EXACT is INTER_NEAREST
    # for an integer factor, and cheaper)
    thr_ds = kinect_edge_threshold_m(zref, cfg)
    thr_ds *= 1.5
    zup = cv2.resize(zref, None, fx=ds, fy=ds, interpolation=cv2.INTER_NEAREST_EXACT)
    thr = cv2.resize(thr_ds, None, fx=ds, fy=ds, interpolation=cv2.INTER_NEAREST_EXACT)
    fy0, fx0 = y0 * ds, x0 * ds
    fy1, fx1 = min(H, fy0 + zup.shape[0]), min(W, fx0 + zup.shape[1])
    zup, thr = zup[:fy1 - fy0, :fx1 - fx0], thr[:fy1 - fy0, :fx1 - fx0]
    # The component's 3x3 dilation, upsampled: where zref > 0 (its depths are valid readings,
    # > min_depth_m > 0, and the masked depth is 0 elsewhere) -- one compare instead of a
    # dilation and an upsampling of the mask.
    up = np.greater(zup, 0.0).view(np.uint8)
    d = depth[fy0:fy1, fx0:fx1]
    # keep = up & (d > 0) & (|d - zup| < thr), as 0/1 uint8 through cv2 (one pass per step,
    # no temporaries; cv2.absdiff is the same float32 |d - zup|)
    keep = cv2.bitwise_and(up, cv2.compare(cv2.absdiff(d, zup), thr, cv2.CMP_LT))
    if not thr_ds.max(initial=0.0) < cfg.min_depth_m:
        # (where zup > 0 it is a reading beyond min_depth_m, so no reading (d = 0) is within
        # thr of it when every thr is below min_depth_m -- the default's at most 0.32 m at 4 m
        # against 0.5: the test then changes nothing)
        keep = cv2.bitwise_and(keep, cv2.compare(d, 0.0, cv2.CMP_GT))
    if floor is not None:  # the floor next to the feet is at the feet's depth: cut by height
        # (the plane's full-resolution ray grid, kept with the plane: the same numbers as
        # forming them for this box, without doing it every frame)
        ray_up = floor.ray_dot_up((H, W), intr, 1)[fy0:fy1, fx0:fx1]
        rows = _rows_near_floor(ray_up, float(zref.max(initial=0.0) + thr_ds.max(initial=0.0)), floor, cfg)
        if rows is not None:
            r0, r1 = rows
            height = d[r0:r1] * ray_up[r0:r1]
            height += floor.camera_height_m
            keep[r0:r1] &= (height > cfg.floor_tol_m).view(np.uint8)
    # Pixels with no reading inside the person (hair, dark cloth) stay the person's when
    # enclosed by it: a 3x3 closing, applied to the no-reading pixels only.
    closed = cv2.morphologyEx(keep, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
    closed &= (d == 0).view(np.uint8)
    keep |= closed
    return keep.view(bool), (fy0, fx0)
