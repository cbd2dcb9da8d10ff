#!/usr/bin/env python3
"""Accuracy of the pipeline on a fresh labelled synthetic set, printed like the paper's Table IV.

Renders `kinect_io.synthetic.evaluation_scenarios` (fresh people and seeds the pipeline was not
tuned on; distances 1.0-3.5 m, every skin tone and arm configuration), runs the pipeline on every
frame and compares each static pose with the hold it was detected in:

  level / finer agreement %  and Cohen's kappa (level) over the holds that were found,
  holds found %              holds (>= 4 s) with a static pose detected inside them,
  phantoms                   static poses detected while the person was in a transition,
  part IoU                   per-part segmentation IoU against the ground-truth labels.

Rows: "paper" = the full pipeline (segmentation steps 1-6 + steps 7-9); "oracle" = the ground-
truth labels fed to steps 7-9 (separates segmentation errors from fitting/classification ones).
Broken down by distance band and by arm configuration.

    python scripts/evaluate.py [--seed 101] [--poses 30] [--quick] [--methods ellipsoid] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

from kinect_io.body import PART_LABELS  # noqa: E402
from woz_console.perception.pipeline import Pipeline, PipelineConfig, PipelineSettings  # noqa: E402
from woz_console.recording.agreement import cohens_kappa  # noqa: E402

IOU_PARTS = ("head", "upper_trunk", "lower_trunk", "left_lower_arm", "right_lower_arm",
             "left_upper_arm", "right_upper_arm")
BANDS = ((1.0, 1.5), (1.5, 2.0), (2.0, 2.5), (2.5, 3.0), (3.0, 3.6))
# Issue 7: arm configurations with a hand or forearm in front of / touching the body (where the
# paper's Kinect skeleton failed, III-B-1).
HAND_IN_FRONT = ("crossed_front", "hand_to_chin_on_other_arm", "hand_on_head_other_behind",
                 "grasp_other_elbow", "hands_clasped_front")


def _kappa(truth: list[str], predicted: list[str]) -> float:
    """Cohen's kappa (the recorder's agreement code; NaN where it is undefined, e.g. one class only)."""
    k = cohens_kappa(truth, predicted).kappa
    return float("nan") if k is None else k


@dataclass
class MethodRun:
    """Everything one pipeline variant produced over the set."""

    name: str
    pipeline: Pipeline
    poses: list = field(default_factory=list)  # (StaticPose at detection, hold_id or None, held)
    inter: dict = field(default_factory=lambda: defaultdict(float))  # (part, band) -> pixels
    union: dict = field(default_factory=lambda: defaultdict(float))
    seg_ms: list = field(default_factory=list)


def _band(distance_m: float) -> str:
    for lo, hi in BANDS:
        if lo <= distance_m < hi:
            return f"{lo:.1f}-{min(hi, 3.5):.1f} m"
    return f">{BANDS[-1][1]:.1f} m"


def run(args: argparse.Namespace) -> dict:
    from kinect_io.synthetic import evaluation_scenarios

    ev = evaluation_scenarios(seed=args.seed, n_poses=args.poses, per_person=args.per_person,
                              misreg_px=getattr(args, "misreg", 0))
    holds = {h.hold_id: h for h in ev.holds}
    methods = [MethodRun("oracle", Pipeline(PipelineConfig(pipeline=PipelineSettings(segmentation="oracle"))))]
    if not args.oracle_only:
        methods.insert(0, MethodRun("paper", Pipeline(PipelineConfig())))
    # Issue 7: the skeleton baseline reads the same static poses, on the same frames, as each
    # pipeline row (rows skeleton@paper, skeleton@oracle).
    skeletons = {}
    if "skeleton" in getattr(args, "method_set", ()):
        from woz_console.skeleton import SkeletonBaseline
        from woz_console.skeleton.compare import SkeletonAtStaticPoses

        baseline = SkeletonBaseline()
        skeletons = {m.name: (SkeletonAtStaticPoses(baseline), MethodRun(f"skeleton@{m.name}", m.pipeline))
                     for m in methods}
    source = ev.open(realtime=False)
    total = len(source)
    t0 = time.monotonic()
    for k, frame in enumerate(source):
        gt = frame.ground_truth
        band = _band(gt.distance_m)
        for m in methods:
            r = m.pipeline.process(frame)
            if "segment_ms" in r.timings_ms:
                m.seg_ms.append(r.timings_ms["segment_ms"])
            if r.new_static_pose is not None:
                m.poses.append([r.new_static_pose, gt.hold_id if gt.held else None, gt.held])
            if r.ended_static_pose is not None:
                _set_end(m, r.ended_static_pose)
            if m.name in skeletons:
                skeletons[m.name][0].step(frame, r, gt.hold_id if gt.held else None, gt.held)
            if m.name == "paper" and r.parts is not None and k % args.iou_every == 0:
                for name in IOU_PARTS:
                    lab = int(PART_LABELS[name])
                    p, g = r.parts.labels == lab, gt.labels == lab
                    u = float(np.count_nonzero(p | g))
                    if u:
                        m.inter[(name, band)] += float(np.count_nonzero(p & g))
                        m.union[(name, band)] += u
        if k % 50 == 0:
            el = time.monotonic() - t0
            sys.stderr.write(f"\revaluate: frame {k + 1}/{total} ({el:.0f} s)")
            sys.stderr.flush()
    for m in methods:
        last = m.pipeline.finish()
        if last is not None:
            _set_end(m, last)
        if m.name in skeletons:
            skeletons[m.name][0].end(last)
    for follower, run_ in skeletons.values():
        run_.poses = follower.poses
    sys.stderr.write("\n")
    return {"spec": ev.spec, "n_frames": total, "holds": holds,
            "results": {m.name: _score(m, holds) for m in methods + [r for _, r in skeletons.values()]}}


def _set_end(m: MethodRun, ended) -> None:
    for entry in m.poses:
        if entry[0].pose_id == ended.pose_id:
            entry[0] = ended


def _score(m: MethodRun, holds: dict) -> dict:
    found: dict[int, object] = {}
    phantoms = duplicates = 0
    for pose, hold_id, held in m.poses:
        if not held or hold_id is None:
            phantoms += 1
        elif hold_id in found:
            duplicates += 1
        else:
            found[hold_id] = pose
    scorable = [h for h in holds.values() if h.t_end_s - h.t_start_s >= 4.0]

    def agg(sel) -> dict:
        sel = list(sel)
        got = [h for h in sel if h.hold_id in found]
        lv_t = [h.level for h in got]
        lv_p = [found[h.hold_id].accessibility.level for h in got]
        fin = [found[h.hold_id].accessibility.finer == h.finer for h in got]
        feats = {}
        for feat in ("upper_trunk", "lower_trunk", "lean", "arm_left", "arm_right", "arms"):
            ok = [getattr(found[h.hold_id].features, feat).value == getattr(h, feat) for h in got]
            feats[feat] = 100.0 * float(np.mean(ok)) if ok else float("nan")
        return {"n_holds": len(sel), "found_pct": 100.0 * len(got) / len(sel) if sel else float("nan"),
                "level_pct": 100.0 * float(np.mean([a == b for a, b in zip(lv_t, lv_p)])) if got else float("nan"),
                "finer_pct": 100.0 * float(np.mean(fin)) if got else float("nan"),
                "kappa": _kappa(lv_t, lv_p) if got else float("nan"), "features_pct": feats}

    out = {"all": agg(scorable), "phantoms": phantoms, "duplicates": duplicates,
           "bands": {b: agg(h for h in scorable if _band(h.distance_m) == b) for b in sorted({_band(h.distance_m) for h in scorable})},
           "arms": {a: agg(h for h in scorable if h.arm_config == a) for a in sorted({h.arm_config for h in scorable})},
           "seg_ms_median": float(np.median(m.seg_ms)) if m.seg_ms else float("nan")}
    if m.union:
        iou = {}
        for name in IOU_PARTS:
            i = sum(v for (p, _), v in m.inter.items() if p == name)
            u = sum(v for (p, _), v in m.union.items() if p == name)
            iou[name] = i / u if u else float("nan")
        out["iou"] = iou
        out["iou_bands"] = {b: {name: (m.inter[(name, b)] / m.union[(name, b)] if m.union[(name, b)] else float("nan"))
                                for name in IOU_PARTS} for b in sorted({b for (_, b) in m.union})}
    out["misses"] = [_miss(found.get(h.hold_id), h) for h in scorable
                     if h.hold_id not in found or found[h.hold_id].accessibility.finer != h.finer]
    return out


def _miss(pose, h) -> str:
    want = f"{h.upper_trunk}/{h.lower_trunk} {h.lean} {h.arm_left},{h.arm_right} -> {h.level}({h.finer})"
    where = f"hold {h.hold_id} {h.pose_name}/{h.arm_config} at {h.distance_m:.1f} m"
    if pose is None:
        return f"{where}: NOT FOUND (truth {want})"
    f = pose.features
    got = (f"{f.upper_trunk.value}/{f.lower_trunk.value} {f.lean.value} {f.arm_left.value},{f.arm_right.value}"
           f" -> {pose.accessibility.level}({pose.accessibility.finer})")
    yaw = (f"yaw {_deg(f.upper_trunk.measure_deg)}/{_deg(f.lower_trunk.measure_deg)}"
           f" (true {h.upper_trunk_yaw_deg:.1f}/{h.lower_trunk_yaw_deg:.1f}), lean {_deg(f.lean.measure_deg)}"
           f" (true pitch/roll {h.lean_pitch_deg:.1f}/{h.lean_roll_deg:.1f})")
    return f"{where}: got {got}, truth {want}; {yaw}"


def _nan_to_none(v):
    if isinstance(v, float) and v != v:
        return None
    if isinstance(v, dict):
        return {k: _nan_to_none(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_nan_to_none(x) for x in v]
    return v


def _deg(v: float | None) -> str:
    return "n/a" if v is None else f"{v:.1f}"


def _fmt(v: float, pct: bool = True) -> str:
    if v != v:  # nan
        return "   -  "
    return f"{v:5.1f}%" if pct else f"{v:6.3f}"


def print_report(res: dict) -> None:
    print(f"evaluation set: synthetic:{res['spec']}  ({res['n_frames']} frames, {len(res['holds'])} holds)")
    print("targets: level >= 97 %, finer >= 95 %, kappa >= 0.95, holds found >= 95 %, no phantoms, IoU >= 0.8")
    print()
    print(f"{'method':<22}{'level':>8}{'finer':>8}{'kappa':>8}{'found':>8}{'phantom':>9}{'dup':>5}{'holds':>7}")
    for name, r in res["results"].items():
        a = r["all"]
        label = {"paper": "ellipsoid (paper seg)", "oracle": "ellipsoid (oracle seg)",
                 "skeleton@paper": "skeleton @paper poses",
                 "skeleton@oracle": "skeleton @oracle poses"}.get(name, name)
        print(f"{label:<22}{_fmt(a['level_pct']):>8}{_fmt(a['finer_pct']):>8}{_fmt(a['kappa'], False):>8}"
              f"{_fmt(a['found_pct']):>8}{r['phantoms']:>9}{r['duplicates']:>5}{a['n_holds']:>7}")
    for name, r in res["results"].items():
        print(f"\n[{name}] feature agreement %: " + ", ".join(
            f"{k} {v:.0f}" for k, v in r["all"]["features_pct"].items()))
        print(f"[{name}] by distance band:")
        for b, a in r["bands"].items():
            print(f"   {b:<12} level {_fmt(a['level_pct'])} finer {_fmt(a['finer_pct'])} "
                  f"found {_fmt(a['found_pct'])}  n={a['n_holds']}")
        print(f"[{name}] by arm configuration:")
        for b, a in r["arms"].items():
            print(f"   {b:<30} level {_fmt(a['level_pct'])} finer {_fmt(a['finer_pct'])} "
                  f"found {_fmt(a['found_pct'])}  n={a['n_holds']}")
        front = [r["arms"][a] for a in HAND_IN_FRONT if a in r["arms"]]
        if front:  # issue 7: hands in front of / touching the body, together (over the holds found)
            n = sum(a["n_holds"] for a in front)
            got = [(a, a["found_pct"] * a["n_holds"] / 100.0) for a in front if a["level_pct"] == a["level_pct"]]
            k = sum(w for _, w in got)
            lv = sum(a["level_pct"] * w for a, w in got) / k if k else float("nan")
            fi = sum(a["finer_pct"] * w for a, w in got) / k if k else float("nan")
            print(f"[{name}] hand in front of / touching the body ({len(front)} configurations): "
                  f"level {_fmt(lv)} finer {_fmt(fi)}  n={n}")
        if "iou" in r:
            print(f"[{name}] segmentation IoU: " + ", ".join(f"{k} {v:.2f}" for k, v in r["iou"].items()))
            for b, d in r["iou_bands"].items():
                print(f"   {b:<12} " + ", ".join(f"{k} {v:.2f}" for k, v in d.items()))
        print(f"[{name}] segmentation median {r['seg_ms_median']:.1f} ms/frame")
        if r["misses"]:
            print(f"[{name}] disagreements / misses:")
            for line in r["misses"]:
                print("   " + line)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=101, help="evaluation set seed (fresh: not used in tuning)")
    parser.add_argument("--poses", type=int, default=30, help="held poses (besides each person's init pose)")
    parser.add_argument("--per-person", type=int, default=5, help="poses per synthetic person")
    parser.add_argument("--quick", action="store_true", help="a small set (10 poses) for a smoke run")
    parser.add_argument("--methods", default="ellipsoid", help="comma-separated: ellipsoid, skeleton (BlazePose baseline, issue 7)")
    parser.add_argument("--oracle-only", action="store_true", help="only the ground-truth-segmentation row")
    parser.add_argument("--iou-every", type=int, default=3, help="IoU on every N-th frame")
    parser.add_argument("--json", metavar="FILE", help="also write the numbers as JSON")
    parser.add_argument("--misreg", type=int, default=0, choices=range(0, 5), metavar="PX",
                        help="colour shifted PX pixels right and down against depth (a Kinect's 1-2 px "
                             "registration error): how robust the segmentation is to it")
    args = parser.parse_args()
    methods = {m.strip() for m in args.methods.split(",") if m.strip()}
    unknown = methods - {"ellipsoid", "skeleton"}
    if unknown:
        print(f"evaluate.py: unknown method(s) {', '.join(sorted(unknown))}; available: ellipsoid, skeleton",
              file=sys.stderr)
        return 2
    args.method_set = methods
    if "skeleton" in methods:  # issue 7: needs the optional extra and the fetched model
        args.oracle_only = False
        try:
            from woz_console.skeleton import BlazePoseLandmarker

            BlazePoseLandmarker()
        except Exception as exc:  # noqa: BLE001 - InputError naming what to install
            print(f"evaluate.py: skeleton: {exc}", file=sys.stderr)
            return 2
    if args.quick:
        args.poses, args.iou_every = min(args.poses, 10), max(args.iou_every, 5)
    try:
        import cv2

        cv2.setNumThreads(1)
    except ImportError:  # pragma: no cover
        pass
    res = run(args)
    print_report(res)
    if args.json:
        payload = {k: v for k, v in res.items() if k != "holds"}
        payload["holds"] = [h.to_dict() for h in res["holds"].values()]
        # (strict JSON: an undefined number -- kappa over one class, IoU of a part never seen -- is null)
        Path(args.json).write_text(json.dumps(_nan_to_none(payload), indent=1, default=str, allow_nan=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
