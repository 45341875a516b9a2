"""Render the scene gallery PNG (shape x body catalogue + canonical wrist and front views).

.venv/bin/python scripts/render_gallery.py docs/gallery.png
"""

import argparse
import pathlib

from auginsert.env.gallery import render_gallery

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", type=pathlib.Path, nargs="?", default=pathlib.Path("docs/gallery.png"))
    print(render_gallery(parser.parse_args().out))
