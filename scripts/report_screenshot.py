"""Screenshot the Snakemake report in a real browser (headless Chromium), one PNG per section.

    python scripts/report_screenshot.py report.html docs/report [--sections Figures Tables]

Needs Playwright's Python package (``pip install playwright``, in any environment: it is not a
project dependency) and a Chromium (Debian's ``chromium``: ``--chromium /usr/bin/chromium``, the
default). Opens the report, clicks each section of its menu by name and writes
``<out>_<section>.png`` of the full page, so a person can check that the figures, the learning
curves and the findings table are there and legible without opening a browser.
"""

from __future__ import annotations

import argparse
import pathlib

CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("report", type=pathlib.Path)
    parser.add_argument("out", help="path prefix of the PNGs")
    parser.add_argument("--sections", nargs="+", default=["Figures", "Learning curves", "Tables"])
    parser.add_argument("--show", nargs="*", default=["train_sets"], help="an entry to open in a section")
    parser.add_argument("--chromium", default="/usr/bin/chromium")
    parser.add_argument("--width", type=int, default=1400)
    parser.add_argument("--height", type=int, default=1000)
    args = parser.parse_args()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=args.chromium, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": args.width, "height": args.height})
        page.goto(args.report.resolve().as_uri())
        page.wait_for_selector("#loading-screen", state="hidden", timeout=60_000)
        page.screenshot(path=f"{args.out}_start.png", full_page=True)
        for section in args.sections:  # each from the start page: a category's menu replaces the others
            page.goto(args.report.resolve().as_uri())
            page.wait_for_selector("#loading-screen", state="hidden", timeout=60_000)
            page.get_by_text(section, exact=True).first.click()
            page.wait_for_timeout(1500)  # the report renders the section's menu
            path = f"{args.out}_{section.lower().replace(' ', '_')}.png"
            page.screenshot(path=path, full_page=True)
            print(f"{section}: {path}")
            for item in args.show:  # an entry of the section shown, e.g. one figure
                entry = page.get_by_text(item, exact=True)
                if entry.count():  # its row's first button, the eye icon, shows it
                    row = entry.first.locator("xpath=ancestor::*[.//button or .//a][1]")
                    row.locator("button, a").first.click()
                    page.wait_for_timeout(2500)
                    name = item.rsplit("/", 1)[-1].replace(".", "_")
                    path = f"{args.out}_{section.lower().replace(' ', '_')}_{name}.png"
                    page.screenshot(path=path, full_page=True)
                    print(f"{section} / {item}: {path}")
                    break
        browser.close()


if __name__ == "__main__":
    main()
