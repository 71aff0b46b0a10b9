"""Open a recording in Debian's headless chromium through selenium (for the browser test and the benchmark).

Only the system's browser and driver are used (apt-get install chromium chromium-driver); nothing downloads one.
WebGL runs on the CPU (SwiftShader) and no host name resolves, so a page that fetched anything would show it.
"""

from __future__ import annotations

from pathlib import Path

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
VIEWPORT_PX = (1280, 720)  # the size the broadcast view is framed for (envs.viewer.camera.FRAME_ASPECT)
CHROMIUM_FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync", "--disable-dev-shm-usage",
    "--use-angle=swiftshader", "--enable-unsafe-swiftshader",  # WebGL on the CPU
    "--host-resolver-rules=MAP * ~NOTFOUND",  # offline: no name resolves
)


def missing_browser() -> str | None:
    """Why a headless chromium cannot be started here, or None if it can."""
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "needs selenium (pip install -e .[test])"
    if not (CHROMIUM.exists() and CHROMEDRIVER.exists()):
        return f"needs Debian's chromium and chromium-driver at {CHROMIUM} and {CHROMEDRIVER} " \
               "(apt-get install -y chromium chromium-driver)"
    return None


def headless_chromium(profile_dir: str | Path):
    """A selenium Chrome driver on /usr/bin/chromium, its profile in `profile_dir` (a fresh folder), showing pages
    at VIEWPORT_PX."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = str(CHROMIUM)
    for flag in (*CHROMIUM_FLAGS, f"--user-data-dir={profile_dir}"):
        opts.add_argument(flag)
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=opts)
    width, height = VIEWPORT_PX
    driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride",
                           {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False})
    return driver
