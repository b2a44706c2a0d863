"""A screenshot of a study's ranking page with a ranking in progress, for the docs.

Serves a copy of the study (so its own answers are untouched) on 127.0.0.1 on a free port,
starts a participation in headless system chromium (selenium with the system
chromedriver, as the browser tests do), ranks the first two photos, clicks two candidates of
the third and saves the page at 1200x900.

    .venv/bin/python scripts/study_screenshot.py --study STUDY --out PNG
"""

import argparse
import shutil
import sys
import tempfile
import threading
from pathlib import Path

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
from selenium.webdriver.support.expected_conditions import staleness_of
from selenium.webdriver.support.ui import WebDriverWait

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from sp_drake.study.layout import ITEMS_FILE, MEDIA_DIR  # noqa: E402
from sp_drake.study.server import StudyServer  # noqa: E402

WINDOW = (1200, 900)
ANSWERED = 2  # photos ranked and sent before the screenshot
IMAGES_LOADED = "return Array.from(document.images).every(i => i.complete && i.naturalWidth)"


def browser(profile: Path) -> webdriver.Chrome:
    options = webdriver.ChromeOptions()
    options.binary_location = shutil.which("chromium")
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--no-first-run", "--hide-scrollbars",
                 f"--window-size={WINDOW[0]},{WINDOW[1]}", f"--user-data-dir={profile}"):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=options)
    # The window size includes the browser's own bars; this makes the page itself WINDOW.
    driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", {
        "width": WINDOW[0], "height": WINDOW[1], "deviceScaleFactor": 1, "mobile": False})
    return driver


def candidates(driver) -> list:
    """The ranking page's candidate buttons, once the page and its images are loaded."""
    WebDriverWait(driver, 10).until(lambda d: d.find_elements(By.CSS_SELECTOR, ".cand"))
    WebDriverWait(driver, 10).until(lambda d: d.execute_script(IMAGES_LOADED))
    return driver.find_elements(By.CSS_SELECTOR, ".cand")


def screenshot(study: Path, out: Path) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / "study"
        shutil.copytree(study / MEDIA_DIR, copy / MEDIA_DIR)
        shutil.copy2(study / ITEMS_FILE, copy / ITEMS_FILE)  # the key is not needed
        server = StudyServer(copy, port=0)
        thread = threading.Thread(target=server.serve_forever, daemon=True)
        thread.start()
        driver = browser(Path(tmp) / "profile")
        try:
            driver.get(server.url + "/")
            driver.find_element(By.ID, "start").click()
            for _ in range(ANSWERED):  # so the progress bar shows some progress
                for c in candidates(driver):
                    c.click()
                old = driver.find_element(By.ID, "submit")
                old.click()
                WebDriverWait(driver, 10).until(staleness_of(old))
            cands = candidates(driver)
            for c in (cands[1], cands[0]):  # a ranking in progress: two of them
                c.click()
            driver.execute_script("document.activeElement.blur()")  # no focus ring
            out.parent.mkdir(parents=True, exist_ok=True)
            driver.save_screenshot(str(out))
        finally:
            driver.quit()
            server.shutdown()
            thread.join(timeout=5)
    print(f"wrote {out}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--study", required=True, type=Path, help="a study folder")
    parser.add_argument("--out", required=True, type=Path, help="the PNG to write")
    args = parser.parse_args()
    screenshot(args.study, args.out)


if __name__ == "__main__":
    main()
