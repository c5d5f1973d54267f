"""Helpers for the browser tests: headless Debian Chromium driven by Selenium, offline.

Chromium and chromedriver are used from fixed paths (``/usr/bin/chromium`` and
``/usr/bin/chromedriver``, the Debian packages ``chromium`` and ``chromium-driver``;
override with ``SMCVEL_CHROMIUM`` / ``SMCVEL_CHROMEDRIVER``), so Selenium Manager never
runs and nothing is downloaded. When they are missing the tests are skipped, unless
``SMCVEL_REQUIRE_BROWSER=1`` (set by CI), in which case they fail.

WebGL is drawn by SwiftShader, Chromium's software renderer (there is no GPU with
``--disable-gpu``); recent Chromium versions only allow it for WebGL with
``--enable-unsafe-swiftshader``.
"""

from __future__ import annotations

import io
import os
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

CHROMIUM = os.environ.get("SMCVEL_CHROMIUM", "/usr/bin/chromium")
CHROMEDRIVER = os.environ.get("SMCVEL_CHROMEDRIVER", "/usr/bin/chromedriver")
#: Window size in CSS pixels (the screenshots are of the page's viewport).
WINDOW = (800, 600)
#: Flags asked for by the issue, then those that make WebGL draw in software.
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-extensions",
    "--disable-default-apps",
    "--hide-scrollbars",
    "--force-device-scale-factor=1",
    f"--window-size={WINDOW[0]},{WINDOW[1]}",
)
#: Screenshots are kept here (gitignored): the repository's test-artifacts/ folder.
ARTIFACTS = Path(
    os.environ.get("SMCVEL_ARTIFACTS", Path(__file__).resolve().parents[2] / "test-artifacts")
)


def require_browser() -> None:
    """Skip (or fail, with SMCVEL_REQUIRE_BROWSER=1) when Chromium cannot be driven."""
    missing = [p for p in (CHROMIUM, CHROMEDRIVER) if not os.access(p, os.X_OK)]
    try:
        import selenium  # noqa: F401
    except ImportError:
        missing.append("the selenium Python package")
    if missing:
        message = "browser test needs " + ", ".join(missing) + " (apt: chromium chromium-driver)"
        if os.environ.get("SMCVEL_REQUIRE_BROWSER") == "1":
            pytest.fail(message + "; SMCVEL_REQUIRE_BROWSER=1 forbids skipping")
        pytest.skip(message)


def start_chromium(user_data_dir: Path) -> Any:
    """A headless Chromium WebDriver with a fresh profile in ``user_data_dir``."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in (*CHROMIUM_FLAGS, f"--user-data-dir={user_data_dir}"):
        options.add_argument(flag)
    service = Service(executable_path=CHROMEDRIVER)
    driver = webdriver.Chrome(service=service, options=options)
    driver.set_page_load_timeout(60)
    driver.set_script_timeout(30)
    return driver


def wait_for(driver: Any, script: str, timeout: float = 20.0, *args: Any) -> Any:
    """Poll a JavaScript expression (``return ...``) until it is truthy; return its value."""
    deadline = time.monotonic() + timeout
    value = None
    while time.monotonic() < deadline:
        value = driver.execute_script(script, *args)
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout} s waiting for: {script} (last: {value!r})")


def settle(driver: Any, frames: int = 3) -> None:
    """Let the page draw a few animation frames (meshcat renders in requestAnimationFrame)."""
    driver.execute_async_script(
        """
        const done = arguments[arguments.length - 1];
        let n = arguments[0];
        viewer.set_dirty();
        function step() { if (--n <= 0) { done(true); } else { requestAnimationFrame(step); } }
        requestAnimationFrame(step);
        """,
        frames,
    )


def screenshot(driver: Any, name: str) -> np.ndarray:
    """The viewport as an (H, W, 3) uint8 array, also saved as ARTIFACTS/name.png."""
    from PIL import Image

    png = driver.get_screenshot_as_png()
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    (ARTIFACTS / f"{name}.png").write_bytes(png)
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))


def set_visible(driver: Any, path: str, visible: bool) -> None:
    """Show or hide a meshcat scene node in the page, e.g. "/meshcat/smcvel/robot"."""
    driver.execute_script(
        "viewer.scene_tree.find(arguments[0].split('/').filter(Boolean)).object.visible ="
        " arguments[1]; viewer.set_dirty();",
        path,
        visible,
    )


def screen_box(driver: Any, path: str, image_shape: tuple[int, ...]) -> tuple[int, int, int, int]:
    """Pixel box (x0, y0, x1, y1) of the meshes below a scene node, as the camera sees them.

    The world bounding box of each mesh is projected with the viewer's camera, so the box
    is where the arm stands in a screenshot of shape ``image_shape``.
    """
    ndc = driver.execute_script(
        """
        const THREE = MeshCat.THREE;
        const root = viewer.scene_tree.find(arguments[0].split('/').filter(Boolean)).object;
        viewer.scene.updateMatrixWorld(true);
        viewer.camera.updateMatrixWorld(true);
        const pts = [];
        root.traverse((o) => {
            if (!o.isMesh) return;
            const box = new THREE.Box3().setFromObject(o);
            for (const x of [box.min.x, box.max.x]) for (const y of [box.min.y, box.max.y])
                for (const z of [box.min.z, box.max.z]) {
                    const p = new THREE.Vector3(x, y, z).project(viewer.camera);
                    pts.push([p.x, p.y]);
                }
        });
        return pts;
        """,
        path,
    )
    assert ndc, f"no mesh below {path} in the page"
    p = np.asarray(ndc, dtype=float)
    h, w = image_shape[:2]
    xs = (p[:, 0] + 1.0) / 2.0 * w
    ys = (1.0 - p[:, 1]) / 2.0 * h
    x0, x1 = (int(np.clip(v, 0, w)) for v in (np.floor(xs.min()), np.ceil(xs.max())))
    y0, y1 = (int(np.clip(v, 0, h)) for v in (np.floor(ys.min()), np.ceil(ys.max())))
    return x0, y0, x1, y1


def changed_pixels(
    a: np.ndarray, b: np.ndarray, box: tuple[int, int, int, int] | None = None, threshold: int = 24
) -> int:
    """Number of pixels (inside ``box``) whose colour differs by more than ``threshold``."""
    assert a.shape == b.shape, f"screenshots differ in size: {a.shape} vs {b.shape}"
    diff = np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=2) > threshold
    if box is not None:
        x0, y0, x1, y1 = box
        diff = diff[y0:y1, x0:x1]
    return int(diff.sum())
