"""The default rerun layout for reviewing a session: feeds with boxes, 3D model, level over time, event log."""

from __future__ import annotations

import rerun.blueprint as rrb

from woz_console.recording import entities as E


def build_blueprint() -> rrb.Blueprint:
    """Left: colour with part/skin boxes over depth; middle: 3D points + ellipsoids above the
    accessibility level / finer / stage series; right: the event log. Timeline: source_time."""
    colour = rrb.Spatial2DView(
        name="Colour + parts", origin=E.CAMERA,
        contents=[f"+ /{E.RGB}", f"+ /{E.PART_BOXES}", f"+ /{E.SKIN}", f"+ /{E.FOREGROUND_BOX}",
                  f"+ /{E.PART_LABELS}", f"+ /{E.SKELETON_2D}"])
    depth = rrb.Spatial2DView(name="Depth", origin=E.CAMERA,
                              contents=[f"+ /{E.DEPTH}", f"+ /{E.PART_BOXES}"])
    model = rrb.Spatial3DView(name="3D model", origin=E.WORLD,
                              contents=[f"+ /{E.POINTS}", f"+ /{E.ELLIPSOIDS}", f"+ /{E.CAMERA}", f"+ /{E.SKELETON_JOINTS}",
                                        f"- /{E.RGB}", f"- /{E.DEPTH}", f"- /{E.PART_LABELS}"])
    level = rrb.TimeSeriesView(name="Accessibility level (1=I .. 4=IV), stage", origin="/",
                               contents=[f"+ /{E.LEVEL}", f"+ /{E.STAGE_INDEX}", f"+ /{E.SKELETON_LEVEL}"])
    finer = rrb.TimeSeriesView(name="Finer scale (1-12), held s", origin="/",
                               contents=[f"+ /{E.FINER}", f"+ /{E.HELD}"])
    events = rrb.TextLogView(name="Event log", origin=f"/{E.EVENTS}")
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(colour, depth, row_shares=[3, 2]),
            rrb.Vertical(model, level, finer, row_shares=[3, 2, 2]),
            events,
            column_shares=[3, 3, 3]),
        rrb.TimePanel(timeline=E.TL_SOURCE),
        collapse_panels=False)
