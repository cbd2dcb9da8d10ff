"""Fixtures shared by every test folder: one headless Chromium per session.

Playwright's sync API allows one driver per thread, so every browser test (console, device
panel) shares this session-scoped context instead of starting its own.
"""

import shutil
import tempfile
from pathlib import Path

import pytest

from browser_support import ARTIFACTS, CHROMIUM, CHROMIUM_ARGS


@pytest.fixture(scope="session")
def browser():
    if not Path(CHROMIUM).exists():
        pytest.skip("Debian chromium (/usr/bin/chromium) is not installed")
    sync_api = pytest.importorskip("playwright.sync_api")
    ARTIFACTS.mkdir(exist_ok=True)
    user_dir = tempfile.mkdtemp(prefix="woz-chromium-")
    with sync_api.sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(user_dir, executable_path=CHROMIUM, args=CHROMIUM_ARGS,
                                                   headless=True, viewport={"width": 1600, "height": 1000})
        try:
            yield ctx
        finally:
            ctx.close()
            shutil.rmtree(user_dir, ignore_errors=True)


