#!/usr/bin/env python3
"""Check the built book: render every page to PNG with headless Chromium and fail on
broken pages.

    .venv/bin/python tools/check_book.py [book/_build/html] [--toc book/_toc.yml]
                                         [--shots DIR] [--no-screenshots]

For every page of the table of contents (the root and the chapters) it checks the HTML:

* every ``<img src=...>`` resolves to an existing file (relative to the page; ``data:``
  URIs are accepted, remote URLs are not, since the book must work offline);
* no error output: no element whose class contains ``error`` or ``traceback`` inside a
  cell output, no element with a class containing ``traceback`` anywhere, and no text
  ``Traceback`` anywhere in the page body;
* no non-finite number shown: no ``nan``, ``NaN``, ``inf`` or ``-inf`` as a word in the
  page's text outside code-cell inputs (a stopped run or a division by zero that reached
  a table, a sentence or a figure's glued caption);
* no Python warning in a cell's output (``SomethingWarning:`` in an output, e.g. numpy's
  ``RuntimeWarning: invalid value encountered``);
* every chapter (the pages under ``chapters:`` in the toc; the root page and the references
  page are exempt) has at
  least one figure: a ``<figure>`` holding an ``<img>`` that resolves, with a caption;

* no result number is typed into the page's prose (:func:`typed_numbers`, on the MyST
  source ``<book>/<page>.md``): decimals, percentages, degrees, powers of ten and cell
  counts outside code cells, math, inline code and roles such as ``{glue:text}`` must come
  from a cell (glue). Allowed: scene inputs (every number of ``model/scenes/*.toml``),
  the short list :data:`ALLOWED` (reference values from the literature, software
  versions), and numbers right after "Eq.", "Sec.", "§", "Fig." or "Table";

then renders the page with Chromium to ``DIR/<page>.png`` (default
``<html>/../screenshots``), letting scripts (MathJax) run first, and checks the rendered
DOM for MathJax errors. Exit code 0 when every page passes, 1 otherwise (each problem is
printed on one line), 2 on bad usage (no built book, no Chromium).
"""
from __future__ import annotations

import argparse
import concurrent.futures
import dataclasses
import html.parser
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile
import urllib.parse

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--hide-scrollbars"]
WINDOW = "1200,4000"

#: typed numbers that are not results of this build: value -> why it may be typed
ALLOWED = {
    "6.69": "reference: log-spiral upper bound of a vertical cut's stability factor (Chen 1975)",
    "30.14": "reference: Prandtl's bearing-capacity factor Nc at phi = 30 deg",
    "0.5": "software version: dolfinx 0.5",
    "1.24": "software version: numpy 1.24.2",
}
#: what a result-like number looks like (as ../shared/tools/typed_numbers.py counts them)
NUMBER = re.compile(r"(?<![\w.])(\d+\.\d+|\d+(?:\.\d+)?\s?%|\d+(?:\.\d+)?\s?°|\d+(?:\.\d+)?\s?k\b|"
                    r"10⁻?[⁰¹²³⁴⁵⁶⁷⁸⁹]+|\d[\d ]*\d\s+cells)")
REFERENCE_BEFORE = re.compile(r"(Sec\.|§|Eq\.|eq\.|Fig\.|Table|Chapter|chapter)\s*$")
#: virtual time (ms) Chromium gives the page's scripts (MathJax typesetting) before capturing
SCRIPT_BUDGET_MS = "20000"


#: chapter pages that need no figure
NO_FIGURE_PAGES = ("references",)


@dataclasses.dataclass
class PageReport:
    name: str
    path: pathlib.Path
    chapter: bool
    images: int = 0
    figures: int = 0
    stderr_outputs: int = 0
    problems: list = dataclasses.field(default_factory=list)


class _PageParser(html.parser.HTMLParser):
    """Collects images, figures, error-like elements and the body text of one page."""

    VOID = {"img", "br", "hr", "meta", "link", "input", "source", "area", "base", "col", "embed",
            "param", "track", "wbr"}

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.stack = []          # (tag, classes) of open elements
        self.images = []         # (src, inside_figure)
        self.figures = []        # dicts: imgs, caption
        self.error_elements = []  # descriptions
        self.stderr_outputs = 0
        self.text = []
        self.shown_text = []     # the text outside code-cell inputs
        self.output_text = []    # the text inside cell outputs
        self._in_script = 0

    def _inside(self, predicate):
        return any(predicate(tag, classes) for tag, classes in self.stack)

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        classes = (attrs.get("class") or "").split()
        in_output = self._inside(lambda t, c: any(x in ("cell_output", "output") for x in c))
        lowered = " ".join(classes).lower()
        if "traceback" in lowered or (in_output and "error" in lowered):
            self.error_elements.append(f"<{tag} class=\"{' '.join(classes)}\">")
        if in_output and "stderr" in lowered:
            self.stderr_outputs += 1
        if tag == "figure":
            self.figures.append({"imgs": [], "caption": False})
        if tag == "figcaption" and self.figures:
            self.figures[-1]["caption"] = True
        if tag == "img":
            src = attrs.get("src") or ""
            in_figure = self._inside(lambda t, c: t == "figure")
            self.images.append(src)
            if in_figure and self.figures:
                self.figures[-1]["imgs"].append(src)
        if tag in ("script", "style"):
            self._in_script += 1
        if tag not in self.VOID:
            self.stack.append((tag, classes))

    def handle_startendtag(self, tag, attrs):
        self.handle_starttag(tag, attrs)
        if tag not in self.VOID and self.stack and self.stack[-1][0] == tag:
            self.stack.pop()

    def handle_endtag(self, tag):
        if tag in ("script", "style"):
            self._in_script = max(0, self._in_script - 1)
        # pop up to the matching tag (tolerates unclosed elements)
        for i in range(len(self.stack) - 1, -1, -1):
            if self.stack[i][0] == tag:
                del self.stack[i:]
                break

    def handle_data(self, data):
        if not self._in_script:
            self.text.append(data)
            if not self._inside(lambda t, c: "cell_input" in c):
                self.shown_text.append(data)
            if self._inside(lambda t, c: any(x in ("cell_output", "output") for x in c)):
                self.output_text.append(data)


#: a non-finite number as a word (nan, NaN, inf, -inf, Infinity), not a part of one
NON_FINITE = re.compile(r"(?<![\\\w.])-?(nan|NaN|NAN|inf|Inf|Infinity)(?![\w(])")
#: a Python warning's category at the start of its message
WARNING = re.compile(r"\b[A-Z]\w*Warning: ")


def _resolves(src: str, page: pathlib.Path) -> bool:
    if src.startswith("data:"):
        return True
    parsed = urllib.parse.urlparse(src)
    if parsed.scheme in ("http", "https") or src.startswith("//"):
        return False  # the book must work offline
    if parsed.scheme == "file":
        target = pathlib.Path(urllib.parse.unquote(parsed.path))
    else:
        target = page.parent / urllib.parse.unquote(parsed.path)
    return bool(parsed.path) and target.is_file()


def inspect_page(path: pathlib.Path, chapter: bool) -> PageReport:
    report = PageReport(name=path.stem, path=path, chapter=chapter)
    if not path.is_file():
        report.problems.append("page missing from the build")
        return report
    parser = _PageParser()
    parser.feed(path.read_text(encoding="utf-8", errors="replace"))
    parser.close()
    report.images = len(parser.images)
    report.stderr_outputs = parser.stderr_outputs
    for src in parser.images:
        if not _resolves(src, path):
            report.problems.append(f"broken image: src={src!r}")
    for element in parser.error_elements:
        report.problems.append(f"error output: {element}")
    if "Traceback" in "".join(parser.text):
        report.problems.append("error output: the text 'Traceback' appears on the page")
    shown = " ".join(parser.shown_text)
    first = {}
    for m in NON_FINITE.finditer(shown):
        first.setdefault(m.group(0), m.start())
    for match, at in sorted(first.items()):
        where = shown[max(0, at - 40): at + 40].replace("\n", " ")
        report.problems.append(f"non-finite number {match!r} shown: ...{where}...")
    for match in sorted({m.group(0) for m in WARNING.finditer(" ".join(parser.output_text))}):
        report.problems.append(f"Python warning in a cell output: {match.strip()}")
    good = [f for f in parser.figures if f["caption"] and any(_resolves(s, path) for s in f["imgs"])]
    report.figures = len(good)
    if chapter and not good:
        report.problems.append("chapter without a figure (a <figure> with an image that resolves and a caption)")
    return report


def scene_inputs(repo: pathlib.Path) -> set[str]:
    """Every number of the scene files (model/scenes/*.toml), as the strings prose may use
    for it ('20', '20.0', '0.005')."""
    import tomllib
    values = set()

    def walk(node):
        if isinstance(node, dict):
            for v in node.values():
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)
        elif isinstance(node, (int, float)) and not isinstance(node, bool):
            values.add(float(node))
    for path in sorted((repo / "model" / "scenes").glob("*.toml")):
        walk(tomllib.loads(path.read_text()))
    return {f"{v:g}" for v in values}


def _prose(text: str) -> list[str]:
    """The prose lines of a MyST page (line numbers kept): front matter, code cells,
    display and inline math, inline code, roles ({glue:text}`...`, {eq}`...`) and
    directive option lines blanked; directive bodies such as figure captions stay prose."""
    def blank(m):
        return "\n" * m.group(0).count("\n")
    text = re.sub(r"\A---\n.*?\n---\n", blank, text, count=1, flags=re.S)
    text = re.sub(r"^```\{code-cell\}.*?^```", blank, text, flags=re.S | re.M)
    text = re.sub(r"^```\{math\}.*?^```", blank, text, flags=re.S | re.M)
    text = re.sub(r"\$\$.*?\$\$", blank, text, flags=re.S)
    text = re.sub(r"\$[^$\n]+\$", "", text)
    text = re.sub(r"\{[a-z:-]+\}`[^`\n]*`", "", text)
    text = re.sub(r"`[^`\n]*`", "", text)
    lines = text.split("\n")
    return ["" if re.match(r"\s*(:[\w-]+:|```)", ln) else ln for ln in lines]


def typed_numbers(source: pathlib.Path, scene_values: set[str]) -> list[str]:
    """Problems: result-like numbers typed into the prose of one MyST page (``scene_values``:
    :func:`scene_inputs`; percentages and powers of ten are never scene inputs)."""
    problems = []
    for n, line in enumerate(_prose(source.read_text(encoding="utf-8")), 1):
        if line.lstrip().startswith("#"):
            continue
        for m in NUMBER.finditer(line):
            if REFERENCE_BEFORE.search(line[:m.start()]):
                continue
            token = m.group(0).replace(" ", "")
            if token in ALLOWED:
                continue
            value = re.fullmatch(r"(\d+(?:\.\d+)?)°?", token)  # a scene input, bare or in degrees
            if value and f"{float(value.group(1)):g}" in scene_values:
                continue
            problems.append(f"typed number {m.group(0).strip()!r} in prose, line {n} "
                            f"(glue it from a cell): {line.strip()[:90]}")
    return problems


def toc_pages(toc: pathlib.Path) -> list[tuple[str, bool]]:
    """[(docname, is_chapter)] from a jupyter-book toc: the root, then the chapters."""
    import yaml
    data = yaml.safe_load(toc.read_text())
    pages = [(str(data["root"]), False)]

    def walk(entries):
        for entry in entries or []:
            if "file" in entry:
                pages.append((str(entry["file"]), True))
            walk(entry.get("sections"))
    walk(data.get("chapters"))
    for part in data.get("parts") or []:
        walk(part.get("chapters"))
    return pages


def _chromium(args: list[str], timeout: float = 120.0) -> subprocess.CompletedProcess:
    profile = tempfile.mkdtemp(prefix="check-book-chromium-")
    try:
        return subprocess.run([CHROMIUM, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *args],
                              capture_output=True, text=True, timeout=timeout)
    finally:
        shutil.rmtree(profile, ignore_errors=True)


def render(report: PageReport, shots: pathlib.Path) -> None:
    """Screenshot the page and check its scripted DOM (MathJax errors)."""
    url = report.path.resolve().as_uri()
    png = shots / f"{report.name}.png"
    png.unlink(missing_ok=True)
    try:  # one Chromium run writes the screenshot and prints the scripted DOM
        shot = _chromium([f"--virtual-time-budget={SCRIPT_BUDGET_MS}", f"--screenshot={png}",
                          f"--window-size={WINDOW}", "--dump-dom", url])
    except subprocess.TimeoutExpired:
        report.problems.append("Chromium timed out rendering the page")
        return
    if shot.returncode != 0 or not png.is_file() or png.stat().st_size < 1000:
        report.problems.append(f"no screenshot (Chromium exit {shot.returncode}): {shot.stderr.strip()[-200:]}")
    # MathJax 2 marks a TeX error with an element of class mjx-merror (CommonHTML output)
    # or the text "Math Processing Error"; its stylesheet mentions the class too, so look
    # for elements only
    dom = shot.stdout
    if re.search(r'class="[^"]*\bmjx-merror\b', dom) or "[Math Processing Error]" in dom:
        report.problems.append("MathJax error in the rendered page (a formula that does not typeset)")
    if "MathJax" in dom and "MathJax_CHTML" not in dom and "\\(" in report.path.read_text():
        report.problems.append("MathJax did not typeset the page's formulas")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("html", nargs="?", default="book/_build/html", type=pathlib.Path)
    ap.add_argument("--toc", type=pathlib.Path, default=None, help="default: <html>/../../_toc.yml")
    ap.add_argument("--shots", type=pathlib.Path, default=None, help="default: <html>/../screenshots")
    ap.add_argument("--no-screenshots", action="store_true", help="check the HTML only")
    ap.add_argument("--jobs", type=int, default=3, help="Chromium processes at a time")
    args = ap.parse_args(argv)
    html_dir = args.html
    toc = args.toc or html_dir.parent.parent / "_toc.yml"
    if not html_dir.is_dir() or not toc.is_file():
        print(f"check_book: no built book at {html_dir} (or no toc at {toc}); run `make report`", file=sys.stderr)
        return 2
    pages = toc_pages(toc)
    reports = [inspect_page(html_dir / f"{name}.html", chapter and name not in NO_FIGURE_PAGES)
               for name, chapter in pages]
    scene_values = scene_inputs(toc.resolve().parent.parent)
    for r in reports:
        source = toc.parent / f"{r.name}.md"
        if source.is_file():
            r.problems += typed_numbers(source, scene_values)
    if not args.no_screenshots:
        if not pathlib.Path(CHROMIUM).exists():
            print(f"check_book: {CHROMIUM} not found (apt-get install chromium)", file=sys.stderr)
            return 2
        shots = args.shots or html_dir.parent / "screenshots"
        shots.mkdir(parents=True, exist_ok=True)
        present = [r for r in reports if r.path.is_file()]
        with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            list(pool.map(lambda r: render(r, shots), present))
    failed = 0
    for r in reports:
        status = "FAIL" if r.problems else "ok"
        print(f"check_book: {status:4s} {r.name:22s} figures {r.figures:2d}  images {r.images:2d}  "
              f"stderr outputs {r.stderr_outputs}")
        for problem in r.problems:
            print(f"check_book:      {r.name}: {problem}")
        failed += bool(r.problems)
    if not args.no_screenshots:
        print(f"check_book: screenshots in {shots}")
    if failed:
        print(f"check_book: {failed} page(s) failed", file=sys.stderr)
        return 1
    print(f"check_book: all {len(reports)} pages pass")
    return 0


if __name__ == "__main__":
    sys.exit(main())
