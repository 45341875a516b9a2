"""Screenshot the README as a browser renders it (headless Chromium): the top of the page and the whole.

    python scripts/readme_screenshot.py docs/report/readme [--chromium /usr/bin/chromium]

Needs Playwright's and Markdown's Python packages (``pip install playwright markdown``, in any
environment: not project dependencies) and a Chromium. Renders ``README.md`` to HTML with GitHub-like
styles beside it (so its relative images and the GIF load) and writes ``<out>_top.png`` (the first
screen) and ``<out>_full.png`` (the whole page).
"""

from __future__ import annotations

import argparse
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
CSS = """body{max-width:980px;margin:24px auto;font-family:Helvetica,Arial,sans-serif;font-size:16px;line-height:1.5;
color:#1f2328;padding:0 32px}table{border-collapse:collapse;display:block;overflow:auto}td,th{border:1px solid #d0d7de;
padding:6px 13px}tr:nth-child(2n){background:#f6f8fa}code{background:#eff1f3;padding:.2em .4em;border-radius:6px;
font-size:85%}pre{background:#f6f8fa;padding:16px;overflow:auto}pre code{background:none;padding:0}img{max-width:100%}
h1,h2{border-bottom:1px solid #d0d7de;padding-bottom:.3em}"""


def main() -> None:
    import markdown
    from playwright.sync_api import sync_playwright

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", help="path prefix of the PNGs")
    parser.add_argument("--chromium", default="/usr/bin/chromium")
    args = parser.parse_args()
    body = markdown.markdown((ROOT / "README.md").read_text(), extensions=["tables", "fenced_code"])
    page = ROOT / ".readme_rendered.html"
    page.write_text(f"<html><head><meta charset='utf-8'><style>{CSS}</style></head><body>{body}</body></html>")
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=args.chromium, args=["--no-sandbox", "--disable-gpu"])
            tab = browser.new_page(viewport={"width": 1100, "height": 1400})
            tab.goto(page.as_uri())
            tab.wait_for_timeout(1500)
            tab.screenshot(path=f"{args.out}_top.png")
            tab.screenshot(path=f"{args.out}_full.png", full_page=True)
            browser.close()
    finally:
        page.unlink()
    print(f"{args.out}_top.png, {args.out}_full.png")


if __name__ == "__main__":
    main()
