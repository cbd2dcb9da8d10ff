"""Only the GUI imports viser, only the recorder imports rerun, only the USB module imports usb."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# top-level module -> the only places allowed to import it (paths relative to the repo root)
ALLOWED = {
    "viser": ("woz_console/gui/",),
    "rerun": ("woz_console/recording/",),
    "usb": ("kinect_io/usb/",),
    "usb1": ("kinect_io/usb/",),
    "libusb_package": ("kinect_io/usb/",),
    "ai_edge_litert": ("woz_console/skeleton/",),
}
PURE = "woz_console/perception/"
PURE_ALLOWED = {"numpy", "scipy", "cv2", "kinect_io", "woz_console", "__future__", "dataclasses",
                "enum", "typing", "math", "functools", "itertools", "collections", "tomllib",
                "pathlib", "json", "abc"}


def _imports(path: Path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module.split(".")[0]


def _sources():
    for top in ("woz_console", "kinect_io", "scripts"):
        yield from sorted((ROOT / top).rglob("*.py"))


def test_heavy_libraries_only_where_allowed():
    offenders = []
    for path in _sources():
        rel = path.relative_to(ROOT).as_posix()
        for mod in _imports(path):
            if mod in ALLOWED and not rel.startswith(ALLOWED[mod]):
                offenders.append(f"{rel} imports {mod}")
    assert not offenders, offenders


def test_perception_is_pure():
    offenders = []
    for path in sorted((ROOT / PURE).rglob("*.py")):
        for mod in _imports(path):
            if mod not in PURE_ALLOWED:
                offenders.append(f"{path.relative_to(ROOT)} imports {mod}")
    assert not offenders, offenders


def test_boundary_test_sees_files():
    # Guard against the test passing vacuously because it found nothing to check.
    assert len(list(_sources())) > 5
    assert any(True for _ in (ROOT / PURE).rglob("*.py"))
