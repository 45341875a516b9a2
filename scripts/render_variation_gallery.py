"""Render the variation gallery PNG from the ``variations:`` section of a config file.

.venv/bin/python scripts/render_variation_gallery.py docs/variations.png [--config config/config.yaml]
"""

import argparse
import pathlib

import yaml

from auginsert.variations.catalog import load_catalog
from auginsert.variations.gallery import render_variation_gallery

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", type=pathlib.Path, nargs="?", default=pathlib.Path("docs/variations.png"))
    parser.add_argument("--config", type=pathlib.Path, default=pathlib.Path("config/config.yaml"))
    parser.add_argument("--instances", type=int, default=3)
    args = parser.parse_args()
    catalog = load_catalog(yaml.safe_load(args.config.read_text())["variations"])
    print(render_variation_gallery(catalog, args.out, instances=args.instances))
