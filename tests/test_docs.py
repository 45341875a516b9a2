"""The user docs do not drift: every relative link and heading anchor in README.md, docs/ and
config/README.md resolves (the file exists; the anchor is a heading of it, by GitHub's rule); the
README's run numbers are the run's files'."""

import json
import pathlib
import re

import pytest
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", ROOT / "config/README.md", *sorted((ROOT / "docs").rglob("*.md"))]
LINK = re.compile(r"!?\[(?:[^\]\[]|\[[^\]]*\])*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
FENCE = re.compile(r"^```.*?^```", re.S | re.M)


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation but '-' and '_' dropped, spaces to '-'."""
    text = re.sub(r"`|\*\*|\*", "", heading.strip().lower())
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(page: pathlib.Path) -> set[str]:
    """The anchors of a page's headings (repeats get -1, -2, ... as on GitHub)."""
    seen: dict[str, int] = {}
    out = set()
    for line in FENCE.sub("", page.read_text()).splitlines():
        if line.startswith("#"):
            base = slug(line.lstrip("#"))
            n = seen.get(base, 0)
            out.add(base if n == 0 else f"{base}-{n}")
            seen[base] = n + 1
    return out


def links(page: pathlib.Path) -> list[str]:
    """Relative link targets of a page, outside code blocks and inline code."""
    text = re.sub(r"`[^`\n]*`", "", FENCE.sub("", page.read_text()))
    return [t for t in LINK.findall(text) if not re.match(r"[a-z]+:", t)]


@pytest.mark.parametrize("page", PAGES, ids=[str(p.relative_to(ROOT)) for p in PAGES])
def test_every_relative_link_and_anchor_resolves(page):
    broken = []
    for target in links(page):
        path, _, anchor = target.partition("#")
        dest = (page.parent / path).resolve() if path else page
        if not dest.exists():
            broken.append(f"{target}: no such file")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            broken.append(f"{target}: no heading #{anchor} in {dest.relative_to(ROOT)}")
    assert not broken, f"{page.relative_to(ROOT)}: " + "; ".join(broken)


def test_the_slug_rule():
    assert slug(" Run on a GPU") == "run-on-a-gpu"
    assert slug(" 7. A clean cold default run (cfc5a7d)") == "7-a-clean-cold-default-run-cfc5a7d"
    assert slug(" `demos`") == "demos"


def _block(text: str, begin: str, end: str) -> str:
    return text.split(begin, 1)[1].split(end, 1)[0].strip("\n")


def test_the_readmes_generated_blocks_are_the_files_they_cite():
    """The findings and heads tables in the README are what scripts/readme_results.py writes from
    docs/results/, and those tables are what auginsert.aggregate computes from docs/results' success
    tables: no number in them is typed by hand."""
    import importlib.util

    import pandas as pd

    from auginsert import aggregate
    from auginsert.aggregate import findings as findings_module
    from auginsert.aggregate import heads
    from auginsert.figures import LABELS

    spec = importlib.util.spec_from_file_location("readme_results", ROOT / "scripts/readme_results.py")
    readme_results = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(readme_results)
    readme, results = (ROOT / "README.md").read_text(), ROOT / "docs/results"

    findings = pd.read_csv(results / "findings.csv")
    assert _block(readme, readme_results.BEGIN, readme_results.END) == readme_results.findings_markdown(findings)
    success = pd.read_csv(results / "success.csv", keep_default_na=False, na_values=[""])
    recomputed = findings_module.findings_table(success)
    assert list(recomputed.ours) == list(findings.ours) and list(recomputed.holds) == list(findings.holds)

    summary = pd.read_csv(results / "summary.csv", keep_default_na=False, na_values=[""])
    figures = readme_results.figures_markdown(summary)
    assert _block(readme, readme_results.FIGURES_BEGIN, readme_results.FIGURES_END) == figures
    recomputed_summary = aggregate.summary_table(success).reset_index(drop=True)
    pd.testing.assert_frame_equal(summary, recomputed_summary, check_dtype=False, rtol=1e-5)

    run = json.loads((results / "run.json").read_text())
    assert _block(readme, readme_results.RUN_BEGIN, readme_results.RUN_END) == readme_results.run_markdown(run)
    config = yaml.safe_load((ROOT / "config/config.yaml").read_text())
    assert _block(readme, readme_results.SCALES_BEGIN, readme_results.SCALES_END) == readme_results.scales_markdown(
        config
    )  # the scales table is the config's, its trainings counted as the workflow plans them

    heads_success = pd.read_csv(results / "policy_heads_success.csv", keep_default_na=False, na_values=[""])
    page = (results / "RUN_policy_heads.md").read_text()
    table = heads.compare(heads_success)
    assert heads.to_markdown_wide(table, LABELS) in page and heads.to_markdown(table) in page


# What a run measured, typed in prose: a success rate (0.93), a % change (-56 %) or a duration (1 h 45).
RUN_NUMBER = re.compile(r"(?<![\w.])[-+]?0\.\d+\b|[-+]?\d+ ?%(?! interval)|\b\d+ h \d+|\b\d+ min\b")
GENERATED = re.compile(r"<!-- (\w+):begin -->.*?<!-- \1:end -->", re.S)


def test_the_readme_quotes_no_run_number_outside_its_generated_blocks():
    """Every number the README quotes from a run sits in a block ``scripts/readme_results.py`` writes
    from the run's files (checked above); the prose around them says what the numbers mean, not
    the numbers again, so a new run cannot leave a stale one behind."""
    text = GENERATED.sub("", FENCE.sub("", (ROOT / "README.md").read_text()))
    text = re.sub(r"`[^`\n]*`|\]\([^)]*\)", "", text)  # inline code and link targets
    assert RUN_NUMBER.findall(text) == []


def test_the_run_number_pattern():
    assert RUN_NUMBER.findall("canonical 0.93, -56 % with base, 1 h 45 min, 37 min") == [
        "0.93",
        "-56 %",
        "1 h 45",
        "37 min",
    ]
    assert RUN_NUMBER.findall("robosuite 1.5.2, a 95 % interval, 84x84, 2 cores, 6 seeds") == []
