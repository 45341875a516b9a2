"""Screenshot the Snakemake report in a real browser (headless Chromium), one PNG per section.

    python scripts/report_screenshot.py report.html docs/report [--sections Figures Tables]

Needs Playwright's Python package (``pip install playwright``, in any environment: it is not a
project dependency) and a Chromium (Debian's ``chromium``: ``--chromium /usr/bin/chromium``, the
default). Opens the report, clicks each section of its menu by name and, in it, the eye icon of
each ``--show`` entry the section lists, writing ``<out>_<section>_<entry>.png`` of the full page
(``<out>_<section>.png``, the section's menu, where it lists none of them), so a person can check
that the figures, the learning curves and the tables are there and legible without opening a
browser. A section alone shows only its menu beside the landing page: the entry is what shows.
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
    parser.add_argument("--show", nargs="*", help="entries to open where a section lists them (default: two figures, "
                        "a learning curve, the findings table)",
                        default=["train_sets", "benchmark", "base/k6/full/seed0",
                                 "results/aggregate/findings.html"])  # fmt: skip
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
            slug = section.lower().replace(" ", "_")
            shown = 0
            for item in args.show:  # an entry of the section shown, e.g. one figure or table
                entry = page.get_by_text(item, exact=True)
                if not entry.count():
                    continue
                row = entry.first.locator("xpath=ancestor::*[.//button or .//a][1]")  # its row's eye icon
                row.locator("button, a").first.click()
                page.wait_for_timeout(2500)
                name = item.rsplit("/", 1)[-1].rsplit(".", 1)[0]
                path = f"{args.out}_{slug}_{name}.png"
                page.screenshot(path=path, full_page=True)
                print(f"{section} / {item}: {path}")
                shown += 1
            if not shown:
                path = f"{args.out}_{slug}.png"
                page.screenshot(path=path, full_page=True)
                print(f"{section} (menu; none of --show listed): {path}")
        browser.close()


if __name__ == "__main__":
    main()
