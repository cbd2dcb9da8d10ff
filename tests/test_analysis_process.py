"""The pipeline in a child process gives the same answers as in-process, passes re-initialisation on, and ends cleanly."""

from __future__ import annotations

import itertools

import pytest

pytestmark = pytest.mark.timeout(180)


def _frames(n: int):
    from kinect_io.source import open_source
    with open_source("synthetic", realtime=False) as src:
        return list(itertools.islice(src, n))


def _summary(result):
    boxes = result.parts.boxes if result.parts is not None else {}
    return (result.index, result.init_state, {k: (b.x0, b.y0, b.x1, b.y1) for k, b in boxes.items() if b is not None})


def test_child_process_matches_the_in_process_pipeline_and_closes():
    pytest.importorskip("woz_console.perception.pipeline")
    from woz_console.analysis_process import AnalysisError, AnalysisProcess
    from woz_console.perception.pipeline import Pipeline, PipelineConfig

    frames = _frames(12)
    local = Pipeline(PipelineConfig())
    child = AnalysisProcess()
    child.start()
    try:
        for i, frame in enumerate(frames):
            if i == 8:  # the operator's re-initialise reaches the child's pipeline with the next frame
                local.request_reinitialise()
                child.request_reinitialise()
            (i_c, state_c, boxes_c), (i_l, state_l, boxes_l) = _summary(child.process(frame)), _summary(local.process(frame))
            assert (i_c, state_c, sorted(boxes_c)) == (i_l, state_l, sorted(boxes_l))
            # Seen once in a few runs: a box edge 1 px apart between the two processes (the same
            # pipeline is deterministic within one process); the answers must agree, not the last pixel.
            for name, box in boxes_c.items():
                assert max(abs(a - b) for a, b in zip(box, boxes_l[name])) <= 2, (i, name, box, boxes_l[name])
    finally:
        child.close()
    assert child._proc.poll() is not None  # noqa: SLF001 - the child has ended
    with pytest.raises(AnalysisError):
        child.process(frames[0])
