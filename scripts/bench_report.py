"""How long the sweep report takes to build and to open in a browser.

    python scripts/bench_report.py RESULTS_DIR [--repeat 3]

Builds ``RESULTS_DIR/report.html`` with :func:`pipeline.report.build_report` (timed), then opens
it in headless Chromium through Selenium and Debian's chromedriver (``apt-get install chromium
chromium-driver``), ``--repeat`` times in fresh browser windows, and prints the best times from
the navigation's start to the page being interactive (``domInteractive``) and to its load event
(every image loaded), and how long sorting the whole table by one column takes (a click on the
head of "area deviation" until the browser has laid the table out again).

For the README's figure: a sweep of the 1399 consecutive pairs of the whole MPEG-7 archive with
two methods,

    mrmorph sweep MPEG7_CE-Shape-1/ -o big --methods mr,linear --workers 2
    python scripts/bench_report.py big
"""

import argparse
import shutil
import time
from pathlib import Path

from pipeline.sweep.page import build_page


def open_browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1400,1000"):
        options.add_argument(arg)
    if shutil.which("chromium"):
        options.binary_location = shutil.which("chromium")
    return webdriver.Chrome(service=Service(executable_path=shutil.which("chromedriver")), options=options)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("folder", type=Path)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    start = time.perf_counter()
    result = build_page(args.folder)
    built = time.perf_counter() - start
    size = result["path"].stat().st_size
    interactive, loaded, sorting = [], [], []
    for _ in range(args.repeat):
        driver = open_browser()
        try:
            driver.get(result["path"].as_uri())
            for _ in range(100):  # the load event may still be running when get() returns
                timing = driver.execute_script("var t = performance.getEntriesByType('navigation')[0];"
                                               "return [t.domInteractive, t.loadEventEnd];")
                if timing[1] > 0:
                    break
                time.sleep(0.05)
            interactive.append(timing[0] / 1000)
            loaded.append(timing[1] / 1000)
            sorting.append(driver.execute_script(
                "var heads = document.querySelectorAll('#rows thead th'), h = null;"
                "heads.forEach(function (x) { if (x.textContent.trim() === 'area deviation') h = x; });"
                "var t0 = performance.now(); h.click(); document.body.offsetHeight;"
                "return (performance.now() - t0) / 1000;"))
        finally:
            driver.quit()
    print(f"{result['rows']} rows, methods {', '.join(result['methods'])}; report.html {size / 1e6:.1f} MB")
    print(f"build {built:.2f} s; in headless Chromium (best of {args.repeat}): interactive {min(interactive):.2f} s, "
          f"loaded {min(loaded):.2f} s, sorting the table {min(sorting):.2f} s")


if __name__ == "__main__":
    main()
