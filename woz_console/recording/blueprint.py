"""The default rerun layout for reviewing a session (feeds with boxes, 3D model, level over time, event log), and how it goes into every segment file."""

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


class SegmentBlueprints:
    """One blueprint stream for all of a recorder's segment files (rerun 0.41.0).

    Why not ``rec.save(path, default_blueprint=build_blueprint())`` per file: every such call
    makes a new native blueprint RecordingStream (its own batcher and stream threads) that the
    file sink never releases — measured 2 threads and ~0.8 MB RSS per call for the life of the
    process, i.e. per segment (docs/conventions.md, "Memory").
    Instead one blueprint stream per recorder is re-logged into a fresh memory sink for each
    file (a memory sink is drained by the file that takes it: it cannot be shared), and
    ``close`` lets rerun reclaim it. This uses rerun's own helpers behind
    ``rr.save`` (``bindings.new_blueprint``, ``Blueprint._log_to_stream``), pinned with the SDK.
    """

    def __init__(self, application_id: str) -> None:
        import rerun_bindings
        from rerun.recording_stream import RecordingStream

        self._bindings = rerun_bindings
        self._blueprint = build_blueprint().to_blueprint()
        self._stream: RecordingStream | None = RecordingStream._from_native(rerun_bindings.new_blueprint(
            application_id=application_id, make_default=False, make_thread_default=False, default_enabled=True))

    def save(self, rec, path: str) -> None:
        """Start writing ``rec`` to ``path`` (the previous file of ``rec`` is finished), the
        default blueprint first — as ``rec.save(path, default_blueprint=...)`` does."""
        if self._stream is None:
            raise RuntimeError("SegmentBlueprints used after close()")
        storage = self._stream.memory_recording().storage  # a new sink on the same stream
        self._stream.set_time("blueprint", sequence=0)
        self._blueprint._log_to_stream(self._stream)
        self._bindings.save(path=str(path), default_blueprint=storage, recording=rec.to_native(),
                            write_footer=True)

    def close(self) -> None:
        """Drop the blueprint stream; rerun frees its threads at the next orphan clean-up
        (``release_orphaned_streams``)."""
        if self._stream is not None:
            self._stream.disconnect()
            self._stream = None


def release_orphaned_streams() -> None:
    """Let rerun end the threads and free the memory of recording streams nothing refers to any
    more. Without it a finished recorder's stream (2 threads, ~0.4 MB) stays for the life of the
    process — one per console session (measured, rerun 0.41.0)."""
    import gc

    import rerun_bindings

    gc.collect()  # the Python RecordingStream objects must be gone first
    rerun_bindings.flush_and_cleanup_orphaned_recordings()
