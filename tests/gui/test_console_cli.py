"""`woz-console` as a user runs it: prints the URL, serves the page, stops cleanly on SIGTERM; bad input = one line."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

from console_support import free_port

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.timeout(120)


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def test_console_prints_url_serves_and_stops_on_sigterm(tmp_path):
    port = free_port()
    proc = subprocess.Popen([sys.executable, "-m", "woz_console", "--port", str(port), "--no-speech",
                             "--sessions-dir", str(tmp_path)], cwd=tmp_path, env=_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        url = None
        t_end = time.monotonic() + 90
        while time.monotonic() < t_end and url is None:
            line = proc.stdout.readline()
            if not line:
                break
            if "operator console at" in line:
                url = line.split(" at ", 1)[1].strip()
        assert url == f"http://127.0.0.1:{port}/", url
        with urllib.request.urlopen(url, timeout=10) as resp:
            assert resp.status == 200 and b"<html" in resp.read(2000).lower()
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=30) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_bad_source_is_one_clear_line(tmp_path):
    missing = tmp_path / "no_such_recording"
    proc = subprocess.run([sys.executable, "-m", "woz_console", "--source", str(missing), "--port", str(free_port())],
                          env=_env(), capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1 and str(missing) in err[0] and "Traceback" not in proc.stderr
