"""Take the docs' screenshots of the operator page and the participant's screen.

``python docs/make_screenshots.py`` runs the virtual lab and a seed-001 session (with its
pages on a free port) in two processes, as a user would in two terminals, opens both
pages in headless chromium once a few online trials are decided, and writes
``docs/images/operator_page.png`` and ``docs/images/participant_screen.png``. Needs
Debian's ``chromium`` and ``chromium-driver``.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

from selenium import webdriver
from selenium.webdriver.chrome.service import Service

IMAGES = Path(__file__).with_name("images")
BIN = Path(sys.executable).parent / "neurocoach"


def main() -> None:
    from neurocoach.ui.server import free_port

    port = free_port()
    url = f"http://127.0.0.1:{port}/"
    out = Path(tempfile.mkdtemp()) / "run"
    lab = subprocess.Popen([BIN, "live", "virtual-lab", "--paradigm", "seed001", "--speed",
                            "3", "--trials", "12"], stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
    time.sleep(3)
    run = subprocess.Popen([BIN, "live", "run", "--paradigm", "seed001", "--trials", "12",
                            "--ui-port", str(port), "--out", str(out)],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    options = webdriver.ChromeOptions()
    options.binary_location = shutil.which("chromium")
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1400,1000",
                "--hide-scrollbars"):
        options.add_argument(arg)
    driver = webdriver.Chrome(service=Service(shutil.which("chromedriver")), options=options)
    try:
        while True:
            time.sleep(1.0)
            try:
                with urllib.request.urlopen(url + "api/status", timeout=2) as answer:
                    status = json.loads(answer.read())
            except OSError:
                continue
            if status.get("phase") == "online" and status["trial"] >= 38:
                break
        driver.get(url)
        time.sleep(2.0)
        IMAGES.mkdir(exist_ok=True)
        driver.save_screenshot(str(IMAGES / "operator_page.png"))
        driver.set_window_size(1000, 700)
        driver.get(url + "participant")
        driver.execute_script("document.getElementById('start').remove()")
        while not driver.execute_script("return window.neurocoachDrawn.length"):
            time.sleep(0.05)
        time.sleep(0.1)
        driver.save_screenshot(str(IMAGES / "participant_screen.png"))
    finally:
        driver.quit()
        run.wait(timeout=300)
        lab.wait(timeout=60)
    print(f"wrote {IMAGES / 'operator_page.png'} and {IMAGES / 'participant_screen.png'}")


if __name__ == "__main__":
    main()
