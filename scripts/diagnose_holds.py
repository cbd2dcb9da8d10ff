#!/usr/bin/env python3
"""Why holds are missed with the paper segmentation: init timeline, per-part box jitter, what broke each hold.

Runs the "paper" pipeline on the same evaluation set as scripts/evaluate.py and prints, per hold:
the initialisation phases seen during it (and how many init phase changes: re-init churn), the
frames with no segmentation, and per part the largest deviation of its normalised box (centroid
x/y, width, height) from the hold-start reference against the static-pose tolerance (2.5 %),
plus how often the part appeared/disappeared. Then it replays the static-pose tracker (II-E)
over the hold and names the part(s) that broke each run before 4 s was reached.

With --hold the run is a replay: per hold, a fresh pipeline sees only the person's start-pose
hold (to initialise) and then the hold itself from --lead-s before its start (the tracker's run
may begin in the transition's tail, as in the full run), a few hundred frames instead of the
whole set. Found / missed can then differ from the full run where the pipeline's state from
earlier holds matters (the arm memory, a re-initialisation); compare replays with replays.

    python scripts/diagnose_holds.py [--seed 101] [--poses 10] [--per-person 5] [--hold ID ...]
"""

from __future__ import annotations

import argparse
import os
import sys
from collections import Counter, defaultdict
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from woz_console.perception import static_pose as sp  # noqa: E402
from woz_console.perception.pipeline import Pipeline, PipelineConfig  # noqa: E402


def _part_changes(ref: dict, cur: dict, tol: float) -> list[str]:
    out = []
    for name in sorted(set(ref) | set(cur)):
        a, b = ref.get(name), cur.get(name)
        if a is None and b is None:
            continue
        if a is None or b is None:
            out.append(f"{name}:{'appeared' if a is None else 'vanished'}")
            continue
        d = a.deviation(b)  # (the four box values: not the marginal flag)
        if d > tol:
            out.append(f"{name}:{d * 100:.1f}%")
    return out


def _replay(frames: list[dict], cfg) -> tuple[float, list[tuple[float, list[str]]]]:
    """The pipeline's own static-pose tracker (II-E) over one hold's frames ->
    (longest run s, [(t, parts that broke a run)])."""
    state, breaks, best = sp.StaticTrackerState(), [], 0.0
    for f in frames:
        before = state
        state, upd = sp.update(state, f["boxes"], f["t"], image_size=f["size"], config=cfg)
        best = max(best, upd.held_s)
        if before.reference is not None and state.t_start != before.t_start:
            cur = f["measure"]
            why = ["no segmentation/required part"] if cur is None else _part_changes(before.reference, cur, cfg.tolerance)
            breaks.append((f["t"], why))
    return best, breaks


def _cause(frames: list[dict], hold, cfg) -> str:
    """One line: why a missed hold was missed (most frames without parts: their reason; else
    the part that broke the static-pose runs most often)."""
    no_parts = Counter(f["status"] for f in frames if f["measure"] is None)
    if sum(no_parts.values()) > len(frames) / 2:
        why = no_parts.most_common(1)[0][0]
        # (numbers in the reason vary frame to frame: keep its words)
        return why.split(":")[0] + (": " + why.split(":")[1].strip()[:60] if ":" in why else "")
    _, breaks = _replay(frames, cfg)
    parts = Counter(ch.split(":")[0] for _, chs in breaks for ch in chs)
    return f"box jitter ({', '.join(p for p, _ in parts.most_common(2))})" if parts else "segmented but no run of 4 s"


def _replay_plan(all_holds, hold_ids, fps: float, n_frames: int, lead_s: float) -> list[tuple[bool, range]]:
    """(fresh pipeline?, frame range) runs: per person (start-pose hold) among the requested
    holds, a fresh pipeline sees that start-pose hold, then each requested hold of theirs from
    lead_s before its start, in time order."""
    by_id = {x.hold_id: x for x in all_holds}
    missing = [hid for hid in hold_ids if hid not in by_id]
    if missing:
        raise SystemExit(f"diagnose_holds: no hold {missing[0]} in this set (holds 0-{len(all_holds) - 1})")
    inits = sorted((x for x in all_holds if x.pose_name == "init"), key=lambda x: x.t_start_s)
    groups: dict[int, list] = defaultdict(list)
    for hid in sorted(set(hold_ids), key=lambda k: by_id[k].t_start_s):
        h = by_id[hid]
        init = max((x for x in inits if x.t_start_s <= h.t_start_s), key=lambda x: x.t_start_s, default=h)
        groups[init.hold_id].append(h)
    plan: list[tuple[bool, range]] = []
    for init_id, members in groups.items():
        init, fresh = by_id[init_id], True
        for h in members:
            first = int(max(0.0, h.t_start_s - lead_s) * fps)
            if fresh and h is not init:  # the person's start pose first, to initialise
                plan.append((True, range(int(init.t_start_s * fps), min(int((init.t_end_s + 0.3) * fps), first))))
                fresh = False
            plan.append((fresh, range(first, min(int(h.t_end_s * fps) + 1, n_frames))))
            fresh = False
    return plan


def _frames(source, plan):
    """(fresh pipeline?, frame) along the plan."""
    for fresh, frames in plan:
        for j, i in enumerate(frames):
            yield fresh and j == 0, source.read_frame(i)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=101)
    parser.add_argument("--poses", type=int, default=10)
    parser.add_argument("--per-person", type=int, default=5)
    parser.add_argument("--hold", type=int, nargs="*", help="only these hold ids (default: all)")
    parser.add_argument("--max-frames", type=int, default=0, help="stop after this many frames (0 = all)")
    parser.add_argument("--max-breaks", type=int, default=4, help="breaks listed per hold")
    parser.add_argument("--lead-s", type=float, default=1.0,
                        help="with --hold: frames replayed before each hold's start (s)")
    args = parser.parse_args()
    import cv2

    cv2.setNumThreads(1)
    from kinect_io.synthetic import evaluation_scenarios

    ev = evaluation_scenarios(seed=args.seed, n_poses=args.poses, per_person=args.per_person)
    holds = {h.hold_id: h for h in ev.holds}
    pipe = Pipeline(PipelineConfig())
    cfg = pipe.config.static_pose
    per_hold: dict[int, list[dict]] = defaultdict(list)
    found: set[int] = set()
    poses: dict = {}  # hold id -> the static pose found in it (its features, printed per hold)
    init_changes: list[tuple[float, str, str]] = []
    last_phase = None
    source = ev.open(realtime=False)
    plan = _replay_plan(ev.holds, args.hold, float(source.nominal_fps),
                        len(source), args.lead_s) if args.hold else [(False, range(len(source)))]
    for k, (fresh, frame) in enumerate(_frames(source, plan)):
        if fresh:
            pipe, last_phase = Pipeline(PipelineConfig()), None
        gt = frame.ground_truth
        r = pipe.process(frame)
        h, w = frame.depth_m.shape
        if r.init_state != last_phase:
            init_changes.append((frame.t_s, str(r.init_state), r.status))
            last_phase = r.init_state
        if r.new_static_pose is not None and gt.held:
            found.add(gt.hold_id)
            poses[gt.hold_id] = r.new_static_pose
        if gt.held and gt.hold_id is not None:
            boxes = r.parts.boxes if r.parts is not None else None
            per_hold[gt.hold_id].append({"t": frame.t_s, "phase": r.init_state, "status": r.status,
                                         "measure": sp.measure_boxes(boxes, (w, h), config=cfg),
                                         "boxes": boxes, "size": (w, h)})
        if args.max_frames and k + 1 >= args.max_frames:
            break
        if k % 100 == 0:
            sys.stderr.write(f"\rdiagnose: frame {k + 1}/{sum(len(r) for _, r in plan)}")
    sys.stderr.write("\n")
    tally: Counter = Counter()
    for hid, frames in per_hold.items():
        if hid in found or (args.hold and hid not in args.hold):
            continue
        tally[_cause(frames, holds[hid], cfg)] += 1
    n_holds = len([h for h in per_hold if not args.hold or h in args.hold])
    print(f"holds found: {n_holds - sum(tally.values())} of {n_holds}; missed by cause:")
    for why, n in tally.most_common():
        print(f"  {n:3d}  {why}")
    print(f"init phase changes: {len(init_changes)}")
    for t, ph, st in init_changes[:60]:
        print(f"  t={t:7.2f} {ph:8s} {st[:90]}")
    for hid in sorted(per_hold):
        if args.hold and hid not in args.hold:
            continue
        h, frames = holds[hid], per_hold[hid]
        phases = Counter(f["phase"] for f in frames)
        reasons = Counter(f["status"] for f in frames if f["measure"] is None)
        best, breaks = _replay(frames, cfg)
        mark = "FOUND" if hid in found else "MISSED"
        print(f"\nhold {hid} {h.pose_name}/{h.arm_config} at {h.distance_m:.1f} m, "
              f"{h.t_end_s - h.t_start_s:.1f} s: {mark}; longest run {best:.1f} s; phases {dict(phases)}")
        for why, n in reasons.most_common(3):
            print(f"  no parts x{n}: {why[:100]}")
        if hid in poses:  # the arms read against the truth (a wrong arm is named with its reason)
            f = poses[hid].features
            print(f"  arms {f.arm_left.value},{f.arm_right.value} (truth {h.arm_left},{h.arm_right}); "
                  f"level {poses[hid].accessibility.level} (truth {h.level})")
            for side in ("left", "right"):
                got = getattr(f, f"arm_{side}")
                if got.value != getattr(h, f"arm_{side}"):
                    print(f"    arm_{side} {got.value}: {got.reason or ''} measure {got.measure_m}")
        # per-part jitter against the hold's first segmented frame (after 0.5 s settling)
        seg = [f for f in frames if f["measure"] is not None and f["t"] >= h.t_start_s + 0.5]
        if seg:
            ref = seg[0]["measure"]
            names = sorted(set().union(*(f["measure"].keys() for f in seg)))
            for name in names:
                vals = [f["measure"].get(name) for f in seg]
                present = [v for v in vals if v is not None]
                flips = sum(1 for a, b in zip(vals, vals[1:]) if (a is None) != (b is None))
                if ref.get(name) is None or not present:
                    dev = float("nan")
                else:
                    dev = max(ref[name].deviation(v) for v in present)
                flag = " <-- over" if (dev == dev and dev > cfg.tolerance) or flips else ""
                # its size over the sliver limit (< 1 - marginal_band: absent; within the band
                # of 1: marginal), over the frames where it has a box at all
                sizes = [sp.sliver_ratio(f["boxes"][name], f["boxes"].get("upper_trunk"), f["size"], config=cfg)
                         for f in seg if f["boxes"] is not None and f["boxes"].get(name) is not None]
                size = f" sliver ratio {min(sizes):.2f}-{max(sizes):.2f}" if sizes else ""
                print(f"  {name:16s} present {len(present):3d}/{len(vals):3d} flips {flips:2d} "
                      f"max dev {dev * 100:5.1f}%{size}{flag}")
        for t, ch in breaks[:args.max_breaks]:
            print(f"  break t={t:7.2f}: {', '.join(ch)}")
        if len(breaks) > args.max_breaks:
            print(f"  ... {len(breaks) - args.max_breaks} more breaks")
    return 0


if __name__ == "__main__":
    sys.exit(main())
