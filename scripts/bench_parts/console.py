"""Console delivery measured in the real browser: feed fps and frame->browser latency (frame index stamped in the JPEG).

Two set-ups: transport only (a cheap moving picture, no analysis: what the feed path itself
costs), and live (the synthetic default through the paper's pipeline, as `woz-console` runs it:
the feed must stay live when the analysis falls behind — analysis fps and skipped frames).
"""

from __future__ import annotations

import itertools
import os
import socket
import statistics
import tempfile
import threading
import time
from pathlib import Path
from typing import Iterator

import numpy as np

NAME = "console"
DESCRIPTION = ("console feed fps and frame->browser latency in headless Chromium (640x480 JPEG, target >= 25 fps, "
               "<= 100 ms), transport only and live with the real pipeline")

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run", "--use-gl=swiftshader",
                 "--enable-unsafe-swiftshader"]

# In the page: for every colour frame the page agent draws (its 'woz-feed-drawn' event, with
# the colour canvas), read the 20-bit index stamp (woz_console.gui.feeds.stamp_index: 8x8 cells,
# start cell white) from the canvas's pixels and note the wall time. Reading a 200x12 corner of
# the canvas costs the page little; the console itself never reads pixels back.
PAGE_JS = """() => {
  window.__seen = [];
  window.__loads = 0;
  document.addEventListener('woz-feed-drawn', (ev) => {
    window.__loads++;
    try {
      const px = ev.detail.canvas.getContext('2d').getImageData(0, 0, 200, 12).data;
      const at = (x, y) => px[(y * 200 + x) * 4];
      if (at(4, 6) < 128) return;  // no start cell
      let v = 0;
      for (let b = 0; b < 20; b++) if (at((b + 1) * 8 + 4, 6) >= 128) v |= (1 << b);
      window.__seen.push([v, Date.now()]);
    } catch (err) {}
  });
}"""


_CLK_TCK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def _proc_table() -> dict[int, tuple[int, str]]:
    """pid -> (ppid, cmdline head) of every process (for the descendants of this one)."""
    out = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            stat = Path(f"/proc/{d}/stat").read_text()
            ppid = int(stat[stat.rindex(")") + 2:].split()[1])
            cmd = Path(f"/proc/{d}/cmdline").read_bytes().split(b"\0")
        except (OSError, ValueError):
            continue
        out[int(d)] = (ppid, " ".join(c.decode(errors="replace") for c in cmd if c))
    return out


def _role(cmdline: str) -> str:
    """A short name for a descendant process: the analysis child, Chromium's process types, the driver."""
    if "woz_console.analysis_process" in cmdline:
        return "analysis child (pipeline)"
    if "chrom" in cmdline:
        for t in ("renderer", "gpu-process", "utility", "zygote"):
            if f"--type={t}" in cmdline:
                return f"chromium {t}"
        return "chromium browser"
    if "playwright" in cmdline or "node" in cmdline.split(" ")[0]:
        return "playwright driver"
    return cmdline.split(" ")[0][-40:]


def _cpu_sample() -> dict[tuple[str, int], tuple[str, float]]:
    """(process role, tid) -> (thread name, CPU seconds so far) for this process's threads (named
    by Python's threading) and every descendant process's threads (summed per process)."""
    me = os.getpid()
    names = {t.native_id: t.name for t in threading.enumerate()}
    table = _proc_table()
    children: dict[int, list[int]] = {}
    for pid, (ppid, _) in table.items():
        children.setdefault(ppid, []).append(pid)
    todo, procs = [me], []
    while todo:
        pid = todo.pop()
        procs.append(pid)
        todo.extend(children.get(pid, ()))
    out = {}
    for pid in procs:
        role = "console (this process)" if pid == me else _role(table.get(pid, (0, "?"))[1])
        try:
            tids = os.listdir(f"/proc/{pid}/task")
        except OSError:
            continue
        for tid in tids:
            try:
                stat = Path(f"/proc/{pid}/task/{tid}/stat").read_text()
            except OSError:
                continue
            fields = stat[stat.rindex(")") + 2:].split()
            cpu_s = (int(fields[11]) + int(fields[12])) / _CLK_TCK
            if pid == me:
                name = names.get(int(tid)) or stat[stat.index("(") + 1:stat.rindex(")")]
                out[(role, int(tid))] = (name, cpu_s)
            else:
                out[(role, pid)] = (role, out.get((role, pid), ("", 0.0))[1] + cpu_s)
    return out


def cpu_budget(before: dict, after: dict, wall_s: float) -> dict[str, float]:
    """Per process role / console thread: % of one core over the window (100 = one core busy)."""
    use: dict[str, float] = {}
    for key, (name, cpu1) in after.items():
        cpu0 = before.get(key, (name, 0.0))[1]
        role = key[0]
        label = f"console thread {name}" if role.startswith("console") else role
        use[label] = use.get(label, 0.0) + (cpu1 - cpu0)
    return {k: round(100.0 * v / wall_s, 1) for k, v in sorted(use.items(), key=lambda kv: -kv[1]) if v > 0.005 * wall_s}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stamped_source(sent: dict[int, float], fps: float, lock: threading.Lock):
    from kinect_io.frames import CameraIntrinsics, RGBDFrame
    from kinect_io.source import FrameSource

    class Source(FrameSource):
        kind = "synthetic"
        description = "bench:moving-square"

        @property
        def nominal_fps(self) -> float:
            return fps

        @property
        def intrinsics(self) -> CameraIntrinsics:
            return CameraIntrinsics()

        def _frames(self) -> Iterator[RGBDFrame]:
            # A room-like image (smooth gradients, some edges and sensor noise): a realistic JPEG size.
            yy, xx = np.mgrid[0:480, 0:640]
            base = np.stack([xx * 150 // 640 + 50, yy * 120 // 480 + 60, (xx + yy) * 80 // 1120 + 80], -1)
            base[(xx // 80 + yy // 60) % 2 == 0] += 25
            base = (base + np.random.default_rng(0).normal(0, 4, base.shape)).clip(0, 255).astype(np.uint8)
            depth = np.full((480, 640), 2.5, np.float32)
            i = 0
            while not self._closed:
                rgb = np.roll(base, i * 3, axis=1)
                with lock:
                    sent[i] = time.time()
                yield RGBDFrame(rgb, depth, i / fps, i)
                i += 1

    return Source(realtime=True)


class _TimedSource:
    """Wraps a real source (the synthetic default): notes when each frame left it."""

    def __init__(self, inner, sent: dict[int, float], lock: threading.Lock) -> None:
        self._inner, self._sent, self._lock = inner, sent, lock
        for name in ("kind", "description", "intrinsics", "nominal_fps", "realtime"):
            setattr(self, name, getattr(inner, name))

    def __iter__(self):
        for frame in self._inner:
            with self._lock:
                self._sent[frame.index] = time.time()
            yield frame

    def close(self) -> None:
        self._inner.close()


def _measure(*, send_buffer_bytes: int, dpr: float | None, duration_s: float, live: bool = False) -> dict:
    from playwright.sync_api import sync_playwright

    from woz_console.app import AppConfig, ConsoleApp

    sent: dict[int, float] = {}
    lock = threading.Lock()
    if live:
        from kinect_io.source import open_source
        source = _TimedSource(open_source("synthetic"), sent, lock)
    else:
        source = _stamped_source(sent, 30.0, lock)
    app = ConsoleApp(AppConfig(port=_free_port(), sessions_dir=Path(tempfile.mkdtemp()), stamp_frames=True,
                               speak=False, send_buffer_bytes=send_buffer_bytes), source=source)
    if not live:
        app.pipeline = None  # transport only: the pipeline's own cost is in the perception benchmarks
        app.pipeline_note = "benchmark: transport only"
    elif app.pipeline is None:
        app.stop()
        return {"console_live_skipped": app.pipeline_note}
    url = app.start()
    if dpr is not None:
        url += f"?fixedDpr={dpr}"
    user_dir = tempfile.mkdtemp(prefix="woz-bench-chromium-")
    try:
        with sync_playwright() as p:
            ctx = p.chromium.launch_persistent_context(user_dir, executable_path=CHROMIUM, args=CHROMIUM_ARGS,
                                                       headless=True, viewport={"width": 1600, "height": 1000})
            page = ctx.new_page()
            page.goto(url)
            page.get_by_role("button", name="EMERGENCY STOP").wait_for(timeout=60000)
            page.evaluate(PAGE_JS)
            # Catch-up: a page that loaded under load first works through the frames that arrived
            # while it was starting; measure the steady state once the newest shown frame is < 0.5 s old.
            t_ready = time.time()
            catch_up_s = None
            while time.time() - t_ready < 60.0:
                time.sleep(0.5)
                last = page.evaluate("() => window.__seen.length ? window.__seen[window.__seen.length - 1] : null")
                with lock:
                    t_sent = sent.get(last[0]) if last else None
                if t_sent is not None and last[1] / 1000.0 - t_sent < 0.5:
                    catch_up_s = time.time() - t_ready
                    break
            page.evaluate("() => { window.__seen = []; }")
            v0, t0, cpu0 = app.snapshot(), time.monotonic(), _cpu_sample()
            time.sleep(duration_s)
            v1, t1, cpu1 = app.snapshot(), time.monotonic(), _cpu_sample()
            seen = page.evaluate("() => window.__seen")
            loads = page.evaluate("() => window.__loads")
            flow = list(app.gui.feed_stats().values()) if hasattr(app.gui, "feed_stats") else []
            ctx.close()
    finally:
        app.stop()
    with lock:
        sent_copy = dict(sent)
    lat_ms = [(t_ms / 1000.0 - sent_copy[i]) * 1000.0 for i, t_ms in seen if i in sent_copy]
    indices = sorted({i for i, _ in seen})
    if len(seen) < 2 or not lat_ms:
        return {"console_browser_frames": len(seen), "console_img_loads": loads,
                "console_error": "no stamped frames reached the page"}
    span_s = (seen[-1][1] - seen[0][1]) / 1000.0
    source_frames = max(sent_copy) - min(indices) + 1 if indices else 0
    out = {
        "console_catch_up_s": None if catch_up_s is None else round(catch_up_s, 1),
        "console_browser_fps": round((len(indices) - 1) / span_s, 1) if span_s > 0 else 0.0,
        "console_latency_ms_median": round(statistics.median(lat_ms), 1),
        "console_latency_ms_p90": round(float(np.percentile(lat_ms, 90)), 1),
        "console_frames_shown": len(indices),
        "console_img_loads": loads,
        "console_frames_skipped_pct": round(100.0 * (1 - len(indices) / max(source_frames, 1)), 1),
        "console_targets": "fps >= 25, median latency <= 100 ms",
        "console_load_average_1min": round(os.getloadavg()[0], 1),  # the browser shares the machine
        "console_flow_mode": flow[0]["mode"] if flow else "no client",
        "console_source_fps": round((v1.frames_seen - v0.frames_seen) / (t1 - t0), 1),
        # % of one core per process / console thread over the window (2 cores = 200 %), and the
        # same as CPU ms per source frame (less sensitive to what else loads the machine).
        "console_cpu_pct": cpu_budget(cpu0, cpu1, t1 - t0),
    }
    source_fps = out["console_source_fps"]
    if source_fps > 0:
        out["console_cpu_ms_per_source_frame"] = {k: round(10.0 * v / source_fps, 1)
                                                  for k, v in out["console_cpu_pct"].items()}
    # The browser's work scales with the frames it shows, not with the source's: on a loaded
    # machine a page that shows fewer frames looks cheaper per source frame. Chromium's CPU per
    # frame shown in the window compares set-ups at different fps.
    shown_fps = len(seen) / (t1 - t0)  # window.__seen was emptied as the window began
    if shown_fps > 0:
        out["console_chromium_cpu_ms_per_shown_frame"] = {
            k: round(10.0 * v / shown_fps, 1) for k, v in out["console_cpu_pct"].items() if k.startswith("chromium")}
    if live and hasattr(v1, "frames_analysed"):
        analysed = v1.frames_analysed - v0.frames_analysed
        skipped = v1.frames_skipped - v0.frames_skipped
        out.update({
            "console_analysis_fps": round(analysed / (t1 - t0), 1),
            "console_frames_not_analysed_pct": round(100.0 * skipped / max(analysed + skipped, 1), 1),
            "console_pipeline_ms_last": None if v1.pipeline_ms is None else round(v1.pipeline_ms, 1),
        })
    return out


def feed_encode_cpu_ms(n_frames: int = 90) -> float:
    """CPU ms per frame of what the console's feed thread does to a frame (woz_console.gui.server
    ConsoleGui._encode): part boxes and the analysis-age tag on the colour, the depth colour map
    with the person outlined, two JPEGs. Synthetic default frames; no browser involved."""
    from kinect_io.source import open_source
    from woz_console.gui import feeds

    with open_source("synthetic", realtime=False) as src:
        frames = list(itertools.islice(src, n_frames))
    cfg = feeds.FeedConfig()
    from woz_console.perception.types import Box
    boxes = {"head": Box(300, 60, 340, 110), "upper_trunk": Box(280, 110, 360, 200)}
    t0 = time.thread_time()
    for f in frames:
        fg = f.ground_truth.labels > 0
        color = feeds.draw_analysis_age(feeds.draw_part_boxes(f.rgb, boxes, cfg), f.index - 2, 2, 66.0)
        feeds.encode_jpeg(color, cfg.jpeg_quality)
        feeds.encode_jpeg_bgr(feeds.colorize_depth_bgr(f.depth_m, cfg, fg), cfg.jpeg_quality)
    return 1000.0 * (time.thread_time() - t0) / len(frames)


def run(args) -> dict:
    feed_ms = {"console_feed_encode_cpu_ms": round(feed_encode_cpu_ms(30 if getattr(args, "quick", False) else 90), 2)}
    if not Path(CHROMIUM).exists():
        return {"console_skipped": "no /usr/bin/chromium", **feed_ms}
    duration_s = 5.0 if getattr(args, "quick", False) else 15.0
    out = dict(feed_ms)
    out.update(_measure(send_buffer_bytes=256 * 1024, dpr=None, duration_s=duration_s))
    # Same, with the 3D view drawn at a quarter of the pixels: on this GPU-less machine the
    # software WebGL renderer competes with the feeds for the CPU (an operator PC has a GPU).
    low = _measure(send_buffer_bytes=256 * 1024, dpr=0.25, duration_s=duration_s)
    out.update({f"{k}_dpr025": v for k, v in low.items()
                if k.startswith(("console_browser_fps", "console_latency", "console_catch_up"))})
    # Live: `woz-console` on the synthetic default with the paper's pipeline (full-resolution 3D view).
    live = _measure(send_buffer_bytes=256 * 1024, dpr=None, duration_s=duration_s, live=True)
    out.update({k.replace("console_", "console_live_", 1): v for k, v in live.items()
                if not k.startswith(("console_targets", "console_img_loads"))})
    return out
