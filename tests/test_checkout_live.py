"""The checkout's plan live under the real fprime-gds (`python -m Ground.checkout --gds`): it
completes through the GDS, and the GDS web UI, loaded in headless Chromium (Debian's
`chromium` and `chromium-driver`, driven by Selenium) while the plan runs, shows the plan's
events and the mobility telemetry."""
from __future__ import annotations

import json
import os
import queue
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from Ground.session import free_port

ROOT = Path(__file__).resolve().parent.parent
# Debian's packages install them in /usr/bin; a PATH without it still finds them.
CHROMIUM = (shutil.which("chromium") or shutil.which("chromium-browser")
            or shutil.which("chromium", path="/usr/bin"))
CHROMEDRIVER = shutil.which("chromedriver") or shutil.which("chromedriver", path="/usr/bin")


def browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                "--window-size=1400,1000"):
        options.add_argument(arg)
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)


def tab(driver, name: str) -> None:
    """Opens a tab of the GDS's navigation bar, as a person clicks it."""
    from selenium.webdriver.common.by import By
    tabs = driver.find_elements(By.XPATH, f"//li[contains(@class,'nav-item')]"
                                          f"[contains(normalize-space(), '{name}')]")
    assert tabs, f"no {name} tab on the page"
    shown = [t for t in tabs if t.is_displayed()] or tabs
    driver.execute_script("arguments[0].scrollIntoView(); arguments[0].click();", shown[0])


def visible_text(driver) -> str:
    from selenium.webdriver.common.by import By
    return driver.find_element(By.TAG_NAME, "body").text


def filter_table(driver, text: str) -> None:
    """Types into the shown table's Filters box, as an operator looks for a row: the GDS's
    tables render about 40 rows of a scrolled list, so a long plan's later events are not
    on the page until the list is filtered (or scrolled) to them."""
    from selenium.webdriver.common.by import By
    boxes = [box for box in driver.find_elements(
        By.XPATH, "//span[normalize-space()='Filters:']/ancestor::div[contains(concat(' ', "
                  "@class, ' '), ' input-group ')][1]//input") if box.is_displayed()]
    if boxes and boxes[0].get_attribute("value") != text:
        boxes[0].clear()
        boxes[0].send_keys(text)


def wait_for_text(driver, tab_name: str, wanted: str, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        tab(driver, tab_name)
        filter_table(driver, wanted)
        time.sleep(0.5)             # the table filters 300 ms after the last key
        if wanted in visible_text(driver):
            return True
        time.sleep(1.0)
    return False


@pytest.mark.skipif(not (CHROMIUM and CHROMEDRIVER), reason="no headless browser: Debian's "
                    "chromium and chromium-driver are not installed (apt-get install chromium "
                    "chromium-driver)")
def test_live_plan_completes_under_the_gds_and_the_web_ui_shows_it(tmp_path):
    gui_port = free_port()
    out = tmp_path / "live"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(
        [sys.executable, "-m", "Ground.checkout", "--gds", "--sols", "1", "--gui", "html",
         "--gui-port", str(gui_port), "--acceleration", "30", "--hold", "5",
         "--start-after", "20", "--out", str(out)],
        cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines: queue.Queue = queue.Queue()
    transcript: list[str] = []

    def reader():
        for line in proc.stdout:
            transcript.append(line)
            lines.put(line)
    threading.Thread(target=reader, daemon=True).start()
    driver = None
    try:
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline:
            try:
                line = lines.get(timeout=1)
            except queue.Empty:
                assert proc.poll() is None, "".join(transcript[-50:])
                continue
            if line.startswith("web UI:"):
                break
        else:
            pytest.fail("the live checkout did not bring the GDS up: " + "".join(transcript[-50:]))
        driver = browser()
        driver.get(f"http://127.0.0.1:{gui_port}/")
        # The page is up before the plan starts (the live mode waits --start-after seconds).
        # The plan's events as they arrive, then the mobility telemetry.
        if not wait_for_text(driver, "Events", "Rce.mobility.DriveStarted", 300):
            driver.save_screenshot(str(tmp_path / "gds-no-drive.png"))
            pytest.fail("no DriveStarted on the Events tab: " + visible_text(driver)[-3000:])
        assert wait_for_text(driver, "Channels", "Rce.mobility.PositionUncertainty", 60)
        if not wait_for_text(driver, "Events", "Rce.navCam.PanoramaTaken", 600):
            driver.save_screenshot(str(tmp_path / "gds-no-panorama.png"))
            pytest.fail("no PanoramaTaken on the Events tab: " + visible_text(driver)[-2000:]
                        + "\n" + "".join(transcript[-30:]))
        driver.save_screenshot(str(tmp_path / "gds-events.png"))
        assert proc.wait(timeout=900) == 0, "".join(transcript[-80:])
    finally:
        if driver is not None:
            driver.quit()
        if proc.poll() is None:
            proc.terminate()
            proc.wait(30)
    doc = json.loads((out / "live.json").read_text())
    assert doc["ok"] and doc["outcome"] == {"start": "OK", "sol1_drive": "OK",
                                            "sol1_localization": "OK"}
    assert doc["localizations_applied"] == 1
    assert "Rce.mobility.LocalizationApplied" in doc["event_names"]
    assert "Rce.mobility.PositionUncertainty" in doc["channel_names"]
    assert "Hbs.locLauncher.RunsAgreed" in doc["event_names"]
