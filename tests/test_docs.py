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


MEASUREMENTS = ROOT / "docs/measurements"
QUESTIONS = sorted(p for p in MEASUREMENTS.iterdir() if p.is_dir())
FILE_TOKEN = re.compile(r"[\w.{},*\-]+\.(?:csv|jsonl|json|png|yaml|md)")


def _named(text: str) -> set[str]:
    """The file names a text mentions, ``a_{x,y}.csv`` expanded, ``a_*.csv`` kept as a pattern."""

    def expand(token: str) -> list[str]:
        brace = re.search(r"\{([^{}]*)\}", token)
        if not brace:
            return [token]
        return [
            x for alt in brace.group(1).split(",") for x in expand(token[: brace.start()] + alt + token[brace.end() :])
        ]

    return {x for token in FILE_TOKEN.findall(text) for x in expand(token.split("/")[-1])}


@pytest.mark.parametrize("question", QUESTIONS, ids=[p.name for p in QUESTIONS])
def test_a_measurement_page_says_its_question_status_commit_cpu_and_command(question):
    lines = (question / "README.md").read_text().splitlines()
    assert lines[0].startswith("# ") and lines[2] == "| question | status | commit | CPU | command |", question.name
    cells = [c.strip() for c in lines[4].strip("|").split("|")]
    assert len(cells) == 5 and all(cells), f"{question.name}: an empty cell in {cells}"
    assert cells[1].startswith(("current", "superseded", "retired")), f"{question.name}: status {cells[1]!r}"


def test_the_log_lists_every_page_and_every_raw_table_is_cited():
    import fnmatch

    log = (MEASUREMENTS / "README.md").read_text()
    assert [q.name for q in QUESTIONS if f"]({q.name}/README.md)" not in log] == []
    assert [p.name for p in MEASUREMENTS.iterdir() if p.is_file() and p.name != "README.md"] == []  # no loose files
    cited = set()
    for page in [
        ROOT / "README.md",
        *ROOT.glob("docs/**/*.md"),
        *ROOT.glob("scripts/*.py"),
        *ROOT.glob("tests/**/*.py"),
    ]:
        cited |= _named(page.read_text())
    raw = [p for q in QUESTIONS for p in q.iterdir() if p.name != "README.md"]
    assert [str(p.relative_to(MEASUREMENTS)) for p in raw if not any(fnmatch.fnmatch(p.name, c) for c in cited)] == []
