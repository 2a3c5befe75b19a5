"""The leaderboard page at full size: synthetic results of every category of the ``full``
protocol (no episode runs), rendered as a static page (tables and inline SVG figures),
byte-identical on every render, readable in headless Chromium with JavaScript off, and
with the same categories and policies as its Markdown twin.

The synthetic results are built like ``wbc-bench evaluate`` builds a results file (the
protocol's episode tasks, per-episode PIs, :func:`~wbc_bench.scoring.aggregate.aggregate`),
so :func:`~wbc_bench.scoring.leaderboard.collect` verifies them like real ones."""

from __future__ import annotations

import html
import json
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from wbc_bench.scoring.aggregate import aggregate
from wbc_bench.scoring.leaderboard import FIGURE_PIS, collect, render_html, render_markdown, write_leaderboard
from wbc_bench.scoring.pis import CONTROLLER_PI_KEYS, PI_KEYS
from wbc_bench.scoring.protocol import load_protocol
from wbc_bench.scoring.results import SCHEMA, SCHEMA_VERSION, atomic_write_json

#: (policy, strength): the fraction of each ladder a synthetic policy survives.
POLICIES = (("mcb", 0.8), ("pd_hold", 0.45), ("zero", -1.0), ("my_lab.policies:LearnedBalancer", 0.6),
            ("sb3:/home/someone/runs/ppo_Push-v0_s3", 0.2))


def synthetic_results(proto, policy: str, strength: float, seed: int) -> dict:
    """A complete results document of ``policy`` on ``proto`` with made-up PIs."""
    rng = np.random.default_rng(seed)
    episodes = []
    for t in proto.episodes:
        names = [n for n, _ in proto.categories[t.category].levels]
        fell = names.index(t.level) / max(1, len(names) - 1) > strength + rng.normal(0, 0.15)
        pis = {k: float(rng.lognormal(0, 1)) for k in PI_KEYS}
        pis.update(fall_check=bool(fell), diverged=False,
                   com_error_rms_m=float(rng.lognormal(np.log(0.3 if fell else 0.01), 0.5)),
                   contact_margin_min_N=float(-rng.lognormal(5, 1) if fell else rng.lognormal(2, 0.5)),
                   tau_ratio_max=float(min(1.0, rng.uniform(0.2, 0.6) + 0.5 * fell)),
                   energy_mech_J=0.0 if policy == "zero" else float(rng.lognormal(np.log(2000 if fell else 50), .4)))
        pis.update({k: None for k in CONTROLLER_PI_KEYS})
        episodes.append(t.to_dict() | {"pis": pis, "trajectory": None, "wall_s": 0.1})
    doc = {"schema": SCHEMA, "schema_version": SCHEMA_VERSION, "complete": True, "policy": policy,
           "env_overrides": {}, "protocol": proto.to_dict(), "trajectories_dir": None, "episodes": episodes,
           "provenance": {"versions": {"wbc-bench": "0.1.0", "mujoco": "4.0.1", "numpy": "2.4.6"},
                          "python": "3.11.7", "platform": "Linux-test", "machine": "x86_64", "cpu_count": "2",
                          "git_commit": f"{seed:040x}", "source_hash": "sha256:" + f"{seed:064x}",
                          "created": "2026-01-01T00:00:00+00:00", "finished": "2026-01-01T00:30:00+00:00",
                          "backend": "local", "workers": 1, "wall_s_last_run": 1800.0}}
    doc["aggregates"] = aggregate(doc["protocol"], episodes)
    return doc


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    """Results of every policy of :data:`POLICIES` on the ``full`` protocol, and the pages."""
    d = tmp_path_factory.mktemp("full")
    proto = load_protocol("full")
    for i, (pol, s) in enumerate(POLICIES):
        atomic_write_json(d / "results" / f"r{i}_full.json", synthetic_results(proto, pol, s, i))
    write_leaderboard(d / "results", d / "LEADERBOARD.md", d / "index.html")
    return d, proto


class _Page(HTMLParser):
    """The parts of the page the tests check: text outside scripts, the attributes of
    every element, and every <svg> with the text of its first child if that is a <title>."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.text, self.svgs, self.tags, self._stack, self._in_script = [], [], [], [], False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.append((tag, a))
        if tag == "script":
            self._in_script = True
        if tag == "svg":
            self.svgs.append({"class": a.get("class", ""), "title": None, "first": True, "n_title": 0})
        elif self.svgs and self.svgs[-1]["first"]:
            self.svgs[-1]["first"] = False
            self.svgs[-1]["first_tag"] = tag
        self._stack.append(tag)

    def handle_endtag(self, tag):
        if tag == "script":
            self._in_script = False
        while self._stack and self._stack.pop() != tag:
            pass

    def handle_data(self, data):
        if self._in_script:
            return
        self.text.append(data)
        if self._stack and self._stack[-1] == "title" and self.svgs and self.svgs[-1].get("first_tag") == "title" \
                and self.svgs[-1]["title"] is None:
            self.svgs[-1]["title"] = data


def parse(page: str) -> _Page:
    p = _Page()
    p.feed(page)
    return p


def policies_and_categories_of_markdown(md: str) -> tuple[set[str], list[str]]:
    cats = re.findall(r"^### Category `([^`]+)`$", md, re.M)
    pols = set(re.findall(r"^\| `([^`]+)` \|", md, re.M))
    return pols, cats


def test_the_page_is_static_and_has_every_category_policy_and_figure(full):
    d, proto = full
    page = (d / "index.html").read_text()
    p = parse(page)
    text = re.sub(r"\s+", " ", "".join(p.text))
    cats = list(proto.categories)
    assert len(cats) >= 14
    for c in cats:
        assert f"Category {c}" in text
        assert ("section", {"class": "category", "id": f"p0-full-{c}", "data-category": c}) in p.tags
    for pol, _ in POLICIES:
        assert pol in text
        rows = [a for t, a in p.tags if t == "tr" and a.get("data-policy") == pol]
        assert len(rows) == 2 + 2 * len(cats)  # overall, provenance, and per category its table and levels
    # figures: the scores, and per category a heat map and the PI strip plots; each titled
    kinds = [s["class"] for s in p.svgs]
    assert kinds.count("fig-scores") == 1
    assert kinds.count("fig-heatmap") == len(cats)
    assert kinds.count("fig-strip") == len(cats) * len(FIGURE_PIS)
    for s in p.svgs:
        assert s["title"], s
    titles = [s["title"] for s in p.svgs]
    assert "Protocol full: scores with 95 % CIs per policy and category" in titles
    for c, spec in proto.categories.items():
        assert f"{c}: fall rate per ladder level ({spec.parameter}, {spec.unit})" in titles
    # one heat-map cell per (policy, level), each with its fall rate and status as a tooltip
    for c, spec in proto.categories.items():
        for lv, _ in spec.levels:
            assert len(re.findall(rf"<title>[^<]* — {re.escape(html.escape(c))} {re.escape(lv)} \(", page)) \
                == len(POLICIES)
    # the page's content needs no script: the only script is the sorting enhancement
    assert page.count("<script") == 1 and "lb-data" not in page and "noscript" not in page


def test_the_page_loads_nothing(full):
    page = (full[0] / "index.html").read_text()
    for bad in ("<script src", "<link", "<img", "<iframe", "@import", "url(", "https://", "src="):
        assert bad not in page
    assert set(re.findall(r"https?://[^\s\"'<>]+", page)) == {"http://www.w3.org/2000/svg"}  # the SVG namespace


def test_the_pages_are_byte_identical_on_every_render(full, tmp_path):
    d, _ = full
    write_leaderboard(d / "results", tmp_path / "LEADERBOARD.md", tmp_path / "index.html")
    assert (tmp_path / "index.html").read_bytes() != b""
    # the source directory is named in the pages, so render from the same directory
    for name in ("LEADERBOARD.md", "index.html"):
        again = (render_markdown if name.endswith(".md") else render_html)(collect(d / "results"),
                                                                             f"{(d / 'results').as_posix()}/*.json")
        assert again.encode() == (d / name).read_bytes()


def test_the_markdown_twin_has_the_same_categories_and_policies(full):
    d, proto = full
    md = (d / "LEADERBOARD.md").read_text()
    pols, cats = policies_and_categories_of_markdown(md)
    assert cats == list(proto.categories)
    assert pols == {p for p, _ in POLICIES}
    p = parse((d / "index.html").read_text())
    assert [a["data-category"] for t, a in p.tags if t == "section" and "data-category" in a] == cats
    assert {a["data-policy"] for t, a in p.tags if t == "tr" and "data-policy" in a} == pols


def test_labels_and_text_are_escaped(tmp_path):
    proto = load_protocol("quick")
    doc = synthetic_results(proto, "evil<b>&co:</script><script>alert(1)</script>", 0.5, 7)
    atomic_write_json(tmp_path / "r" / "evil.json", doc)
    write_leaderboard(tmp_path / "r", tmp_path / "LB.md", tmp_path / "index.html")
    page = (tmp_path / "index.html").read_text()
    assert "<script>alert" not in page and "<b>" not in page and page.count("<script") == 1
    assert "evil&lt;b&gt;&amp;co:&lt;/script&gt;&lt;script&gt;alert(1)&lt;/script&gt;" in page


# --------------------------------------------------------------------------- headless Chromium
def chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    return None


def run_chromium(page: Path, profile: Path, *args: str, javascript: bool = False) -> subprocess.CompletedProcess:
    """Headless Chromium on ``page``. Without ``javascript`` the profile blocks scripts
    (content setting ``javascript: 2``, which also holds in the new headless mode, where
    ``--disable-javascript`` is not applied) and ``--disable-javascript`` is passed too."""
    (profile / "Default").mkdir(parents=True, exist_ok=True)
    if not javascript:
        (profile / "Default" / "Preferences").write_text(
            json.dumps({"profile": {"default_content_setting_values": {"javascript": 2}}}))
    cmd = [chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
           "--disable-component-update", "--no-first-run", "--hide-scrollbars", f"--user-data-dir={profile}",
           *(() if javascript else ("--disable-javascript",)), *args, page.as_uri()]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=180)


def body_attrs(dom: str) -> str:
    m = re.search(r"<body([^>]*)>", dom)
    assert m, dom[:500]
    return m.group(1)


needs_chromium = pytest.mark.skipif(chromium() is None, reason="chromium is not installed (apt-get install chromium)")


@needs_chromium
def test_the_full_page_in_chromium_without_javascript(full, tmp_path):
    d, proto = full
    dom = run_chromium(d / "index.html", tmp_path / "profile", "--dump-dom").stdout
    assert "data-sortable" not in body_attrs(dom)  # the script did not run
    p = parse(dom)
    for c in proto.categories:
        assert ("section", {"class": "category", "id": f"p0-full-{c}", "data-category": c}) in p.tags
    for pol, _ in POLICIES:
        assert sum(1 for t, a in p.tags if t == "tr" and a.get("data-policy") == pol) == 2 + 2 * len(proto.categories)
    assert len(p.svgs) == 1 + len(proto.categories) * (1 + len(FIGURE_PIS)) and all(s["title"] for s in p.svgs)
    shot = tmp_path / "page.png"
    r = run_chromium(d / "index.html", tmp_path / "profile2", "--window-size=1400,3000", f"--screenshot={shot}")
    assert shot.is_file(), r.stderr[-2000:]
    from PIL import Image

    im = Image.open(shot).convert("L")
    assert im.size == (1400, 3000)
    hist = im.histogram()
    assert sum(hist[:128]) > 0.005 * im.size[0] * im.size[1]  # dark pixels: text and figures were drawn
