"""The README and the docs site (``docs/``) tell the truth about the code: the schema tables and
the generated reference pages are current, the measured-results block of docs/results.md is the
output of ``benchmarks/run.py`` (same tables), the architecture map names every module, every
image and relative link resolves, the README stays short, and no page speaks of the work that
made it rather than of the product."""

from __future__ import annotations

import re
import subprocess
import sys
import unicodedata
from pathlib import Path

from conftest import REPO

from pgr_cli.schema import GRASP_COLUMNS, RESULTS_COLUMNS, columns_markdown

BEGIN, END = "<!-- bench:begin -->", "<!-- bench:end -->"
DOCS = REPO / "docs"
README = REPO / "README.md"
RESULTS = DOCS / "results.md"
ARCHITECTURE = DOCS / "development" / "architecture.md"
GENERATE = "python docs/gen_reference.py"


def pages() -> list[Path]:
    """The README and every page of the docs site."""
    return [README, *sorted(DOCS.rglob("*.md"))]


def test_schema_tables_are_current() -> None:
    files = (DOCS / "reference" / "files.md").read_text()
    for columns in (GRASP_COLUMNS, RESULTS_COLUMNS):
        assert columns_markdown(columns) in files, f"regenerate with {GENERATE}"


def test_generated_reference_pages_are_current() -> None:
    """docs/reference/cli.md (the Typer app), the schema tables of files.md and the key tables
    of yaml.md (the pydantic models) are what the generator writes from the code now."""
    proc = subprocess.run([sys.executable, str(DOCS / "gen_reference.py"), "--check"], capture_output=True, text=True, cwd=REPO)
    assert proc.returncode == 0, f"generated pages are not current; regenerate with {GENERATE}\n{proc.stderr}"


def test_the_cli_page_names_every_command_and_option() -> None:
    import typer

    from pgr_cli.cli import app

    cli = (DOCS / "reference" / "cli.md").read_text()
    root = typer.main.get_command(app)
    for name, cmd in root.commands.items():
        assert f"## `pgr {name}`" in cli, name
        for sub in getattr(cmd, "commands", {}):
            assert f"## `pgr {name} {sub}`" in cli, (name, sub)
    for opt in ("--max-combinations", "--pattern-profile", "--noise-output", "--max-cells", "--version"):
        assert f"`{opt}" in cli, opt


def table_structure(markdown: str) -> list[tuple[str, str]]:
    """(heading, table header row) of every ``####`` table, in order."""
    return re.findall(r"^#### (.+)\n\n(\|.*\|)\n\|(?:---\|)+$", markdown, flags=re.M)


def test_results_block_is_the_benchmark_output(data_dir: Path, tmp_path: Path) -> None:
    """docs/results.md's block between the bench markers has the tables (titles, columns, order)
    that ``benchmarks/run.py`` writes to summary.md, from a full run; numbers are not compared
    (they vary from run to run). Runs the benchmark in quick mode (a few seconds)."""
    results = RESULTS.read_text()
    assert results.count(BEGIN) == 1 and results.count(END) == 1
    assert BEGIN not in README.read_text()
    block = results.split(BEGIN)[1].split(END)[0]
    proc = subprocess.run(
        [sys.executable, str(REPO / "benchmarks" / "run.py"), "--quick", "--out", str(tmp_path), "--data", str(data_dir)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    summary = (tmp_path / "summary.md").read_text()
    assert len(table_structure(summary)) == summary.count("\n#### ") >= 10
    assert table_structure(block) == table_structure(summary)
    assert re.search(r"^Measured .*, full mode, ", block, flags=re.M), "regenerate with python benchmarks/run.py --update-docs"
    # the figures that do not vary from run to run (counts and shares on the 132 Vizzy grasps,
    # the same in quick and full mode) are the run's, cell for cell
    ours, run = tables(block), tables(summary)
    for title, columns in DETERMINISTIC.items():
        for col in columns:
            assert column(ours, title, col) == column(run, title, col), (title, col)


LEARN, CURVE = "pgr learn on the 132 Vizzy grasps", "The learned coverage-vs-cost curve"
# the results block's columns whose figures are deterministic
DETERMINISTIC = {
    LEARN: ("frame", "learned patterns (n1, n2)", "CV % equal", "CV mean % error", "CV combinations % of BF", "H4 % equal", "H4 mean % error"),
    CURVE: ("frame", "heuristic", "its combinations % of BF", "its % equal", "curve's coverage % at that cost", "curve above"),
}
# Figures the other pages quote from the results block: (page, the sentence with the figure as a
# regex group, table title, row (its first cells), column). A figure changed by hand on a page,
# or in the block without the pages, fails test_figures_quoted_from_the_results_block_are_its.
QUOTES = [
    ("guides/learn.md", r"finds BF's PGR on ([\d.]+) % of the grasps", LEARN, ("none",), "CV % equal"),
    ("guides/learn.md", r"with a mean error of ([\d.]+) %", LEARN, ("none",), "CV mean % error"),
    ("guides/learn.md", r"mean error of [\d.]+ %, at\s+([\d.]+) % of BF's combinations", LEARN, ("none",), "CV combinations % of BF"),
    ("guides/learn.md", r"H4 there: ([\d.]+) % equal", LEARN, ("none",), "H4 % equal"),
    ("guides/learn.md", r"% equal, ([\d.]+) % error\)", LEARN, ("none",), "H4 mean % error"),
    ("guides/learn.md", r"held out ([\d.]+) % equal; H4", LEARN, ("syngrasp",), "CV % equal"),
    ("guides/learn.md", r"% equal; H4 ([\d.]+) % on the same", LEARN, ("syngrasp",), "H4 % equal"),
    ("guides/learn.md", r"frame it is ([\d.]+) % equal at", CURVE, ("none", "h1"), "its % equal"),
    ("guides/learn.md", r"% equal at ([\d.]+) % of BF's combinations and no whole", CURVE, ("none", "h1"), "its combinations % of BF"),
    ("guides/learn.md", r"finds BF's PGR on at\s+least ([\d.]+) %", CURVE, ("none", "h1"), "curve's coverage % at that cost"),
    ("method.md", r"\| H4 \| 6.68 \| 89.39 \| ([\d.]+) / [\d.]+ \|", LEARN, ("syngrasp",), "H4 mean % error"),
    ("method.md", r"\| H4 \| 6.68 \| 89.39 \| [\d.]+ / ([\d.]+) \|", LEARN, ("syngrasp",), "H4 % equal"),
    ("results.md", r"H4 ([\d.]+) / [\d.]+ \(mean % error", LEARN, ("syngrasp",), "H4 mean % error"),
    ("results.md", r"H4 [\d.]+ / ([\d.]+) \(mean % error", LEARN, ("syngrasp",), "H4 % equal"),
]


def tables(markdown: str) -> dict[str, tuple[list[str], list[list[str]]]]:
    """Every ``####`` table of ``markdown``: title -> (header cells, rows of cells)."""
    out = {}
    for m in re.finditer(r"^#### (.+)\n\n((?:\|.*\|\n?)+)", markdown, flags=re.M):
        lines = [[c.strip() for c in line.strip().strip("|").split("|")] for line in m.group(2).strip().splitlines()]
        out[m.group(1)] = (lines[0], lines[2:])
    return out


def column(tabs: dict, title: str, col: str) -> list[str]:
    ((header, rows),) = [v for k, v in tabs.items() if k.startswith(title)]
    return [row[header.index(col)] for row in rows]


def _same_figure(quoted: str, cell: str) -> bool:
    """The quote is the cell, rounded to the quote's decimals (or the cell to the quote's)."""
    dec = lambda s: len(s.split(".")[1]) if "." in s else 0  # noqa: E731
    q, c = float(quoted), float(cell.rstrip(" %"))
    return round(c, dec(quoted)) == q if dec(quoted) <= dec(cell) else round(q, dec(cell)) == c


def test_figures_quoted_from_the_results_block_are_its() -> None:
    """Every figure of QUOTES (the pages' sentences that quote the results block) is the block's
    cell at its table, row and column, to the decimals quoted."""
    block = RESULTS.read_text().split(BEGIN)[1].split(END)[0]
    tabs = tables(block)
    for page, pattern, title, row, col in QUOTES:
        text = (DOCS / page).read_text()
        if page == "results.md":
            text = text.replace(block, "")
        found = re.findall(pattern, text)
        assert len(found) == 1, (page, pattern, found)
        ((header, rows),) = [v for k, v in tabs.items() if k.startswith(title)]
        cells = [r for r in rows if tuple(r[: len(row)]) == row]
        assert len(cells) == 1, (title, row)
        cell = cells[0][header.index(col)]
        assert _same_figure(found[0], cell), f"{page} quotes {found[0]} where the results block ({title}, {row}, {col}) has {cell}"


def test_architecture_map_matches_the_tree() -> None:
    """Every module of rust/src and python/pgr_cli — each file, and each folder of modules — is
    in the architecture map of docs/development/architecture.md, and every path it names exists."""
    text = ARCHITECTURE.read_text()
    section = text.split("\n## ", 1)[0]  # the map, before the collision library's section
    rows = [line for line in section.splitlines() if line.startswith("| `")]
    assert rows, "the architecture table"
    named: set[str] = set()
    for row in rows:
        cell = row.split("|")[1]
        paths = re.findall(r"`([^`]+)`", cell)
        base = Path(paths[0]).parent
        for p in paths:
            path = Path(p) if "/" in p else base / p
            assert (REPO / path).exists(), path
            named.add(str(path).rstrip("/"))
    modules = [p for p in (REPO / "rust" / "src").iterdir() if p.name not in ("lib.rs",)]
    modules += [p for p in (REPO / "python" / "pgr_cli").iterdir() if p.suffix in (".py", ".pyi") and p.name not in ("__init__.py", "__main__.py")]
    missing = [str(p.relative_to(REPO)) for p in modules if str(p.relative_to(REPO)).rstrip("/") not in named]
    assert not missing, f"modules missing from the architecture map ({ARCHITECTURE.relative_to(REPO)}): {missing}"
    # a folder of modules (rust/src/execution/, rust/src/urdf/, ...) names each of its files in its row
    for folder in (p for p in (REPO / "rust" / "src").iterdir() if p.is_dir()):
        row = next(r for r in rows if r.split("|")[1].strip().strip("`").rstrip("/") == str(folder.relative_to(REPO)))
        files = {f.name for f in folder.glob("*.rs")}
        absent = sorted(f for f in files if f"`{f}`" not in row)
        assert not absent, f"{folder.relative_to(REPO)}: the architecture map's row does not name {absent}"


def test_no_core_file_is_over_420_lines_and_no_module_calls_back() -> None:
    """The house rules of the core: small files; the objective modules depend one way."""
    for path in (REPO / "rust" / "src").rglob("*.rs"):
        n = len(path.read_text().splitlines())
        assert n <= 420, f"{path.relative_to(REPO)} has {n} lines"
        # one unit-test convention: a module's tests live in their own file, `<module>_tests.rs`
        # (`tests.rs` beside a `mod.rs`), declared at the end of the module
        assert not re.search(r"^\s*(?:pub(?:\(\w+\))? )?mod tests \{", path.read_text(), flags=re.M), f"{path.relative_to(REPO)}: inline tests"
    objective = REPO / "rust" / "src" / "objective"
    uses = {p.stem: set(re.findall(r"^use (?:super|crate::objective)::(\w+)", p.read_text(), flags=re.M)) for p in objective.glob("*.rs")}
    assert "syngrasp" not in uses["margin"] and "margin" not in uses["syngrasp"]
    assert not ({"syngrasp", "margin", "index"} & uses["conic"]) and not ({"syngrasp", "margin", "conic"} & uses["index"])


def test_every_image_shown_exists() -> None:
    shown = 0
    for page in pages():
        images = re.findall(r"!\[[^\]]*\]\(([^)\s]+)\)", page.read_text())
        shown += len(images)
        missing = [p for p in images if not (page.parent / p).is_file()]
        assert not missing, f"{page.relative_to(REPO)}: regenerate with python benchmarks/run.py --update-docs: {missing}"
    assert re.search(r"!\[[^\]]*\]\(docs/figures/", README.read_text()), "the README shows a picture"
    assert shown >= 5


def test_the_readme_is_short() -> None:
    n = len(README.read_text().splitlines())
    assert n <= 200, f"README.md has {n} lines (at most 200: the rest belongs in docs/)"


# The product's text speaks of the product: not of work sessions, rounds of work or issue
# numbers, and it cites the method's sections (docs/method.md), not a specification outside the
# repository. Lowercase "specs" in test names and "rounding" are fine.
DIARY = re.compile(
    r"\bsessions?\b|\bthis round\b|\brounds? of (?:work|review)\b|\bround \d+\b|\bissues?\s*#?\d+|"
    r"\bissue #|\bwork items?\b|\bSPEC\b|\bSPEC\.md\b",
    re.I,
)
DIARY_CASE = re.compile(r"\bSPEC\b")


def test_no_page_speaks_of_the_work_instead_of_the_product() -> None:
    found = []
    for page in pages():
        for k, line in enumerate(page.read_text().splitlines(), 1):
            hit = DIARY.search(line)
            if hit and (hit.group(0).lower() != "spec" or DIARY_CASE.search(line)):
                found.append(f"{page.relative_to(REPO)}:{k}: {hit.group(0)!r}: {line.strip()[:100]}")
    assert not found, "pages that speak of the work, not the product:\n" + "\n".join(found)


def _slug(heading: str) -> str:
    """The anchor mkdocs (Python-Markdown's toc) gives a heading."""
    text = re.sub(r"`([^`]*)`", r"\1", heading)
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", text)
    text = re.sub(r"[*_]", "", text)
    text = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode("ascii")
    text = re.sub(r"[^\w\s-]", "", text).strip().lower()
    return re.sub(r"[-\s]+", "-", text)


def anchors(page: Path) -> set[str]:
    text = re.sub(r"^```.*?^```", "", page.read_text(), flags=re.S | re.M)
    found = {_slug(h) for h in re.findall(r"^#{1,6} (.+?)\s*$", text, flags=re.M)}
    return found | set(re.findall(r'<a id="([^"]+)">', text))


def test_every_relative_link_resolves() -> None:
    """Links to files of the repository exist, and their #anchors are headings (or ids) there."""
    broken = []
    for page in pages():
        text = re.sub(r"^```.*?^```", "", page.read_text(), flags=re.S | re.M)
        text = re.sub(r"`[^`\n]*`", "", text)
        for target in re.findall(r"\]\(([^)\s]+)\)", text):
            if re.match(r"[a-z]+:", target):
                continue
            path, _, anchor = target.partition("#")
            dest = (page.parent / path).resolve() if path else page
            if not dest.exists():
                broken.append(f"{page.relative_to(REPO)}: {target} (no such file)")
            elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
                broken.append(f"{page.relative_to(REPO)}: {target} (no such anchor)")
    assert not broken, "\n".join(broken)


def test_the_method_page_has_every_section_the_code_cites() -> None:
    """Every "§n" that the code, the tests and the docs cite is a section of docs/method.md."""
    ids = anchors(DOCS / "method.md")
    cited: set[str] = set()
    for folder in ("python", "rust", "tests", "benchmarks", "docs", "grasps"):
        for path in (REPO / folder).rglob("*"):
            if path.suffix in (".py", ".rs", ".pyi", ".md", ".yaml") and path.is_file():
                cited |= set(re.findall(r"§(\d+[a-z]?)", path.read_text(errors="ignore")))
    cited |= set(re.findall(r"§(\d+[a-z]?)", README.read_text()))
    missing = sorted(n for n in cited if f"s{n}" not in ids and f"s{n.rstrip('abcdefgh')}" not in ids)
    assert not missing, f"sections cited but not in docs/method.md: {missing}"
    for n in ("1", "2", "3", "4", "4a", "4b", "4c", "5", "6", "7", "8", "9", "10", "11"):
        assert f"s{n}" in ids, n


def test_the_readmes_figures_are_its_quick_starts_output() -> None:
    """The README's prose quotes the first summary of its quick start (whose output
    tests/test_doc_commands.py checks against the program): H4's % error in the default frame,
    the learned heuristic's % equal and % error, and its combinations as a share of BF's."""
    text = README.read_text()
    rows = {
        cells[0]: cells
        for cells in (
            [c.strip() for c in line.split("│")[1:-1]] for line in text.split("```console", 1)[1].split("$ pgr compare")[0].splitlines() if line.startswith("│")
        )
    }
    learned = next(k for k in rows if k.startswith("learned:"))
    share = 100 * float(rows[learned][6].replace(",", "")) / float(rows["bf"][6].replace(",", ""))
    for pattern, cell in (
        (r"H4 misses these grasps by ([\d.]+) %", rows["h4"][3]),
        (r"it is exact for ([\d.]+) %", rows[learned][4]),
        (r"mean error\s+([\d.]+) %", rows[learned][3]),
        (r"at ([\d.]+) % of BF's combinations", f"{share:.2f}"),
    ):
        found = re.findall(pattern, text)
        assert len(found) == 1 and _same_figure(found[0], cell), f"README quotes {found} where its quick start has {cell}"


def _rust_modules() -> dict[str, Path]:
    """The crate's modules by path (``crate::a::b``), from the files of rust/src."""
    src = REPO / "rust" / "src"
    out = {}
    for path in src.rglob("*.rs"):
        parts = list(path.relative_to(src).with_suffix("").parts)
        if parts[-1] in ("mod", "lib"):
            parts = parts[:-1]
        out["::".join(["crate", *parts])] = path
    return out


def _rust_edges() -> dict[str, set[str]]:
    """Module -> the modules it names (``use``, or a path in the code) that are neither its
    ancestors nor its descendants: a child naming its parent's items, or a parent re-exporting
    its children, is one room."""
    modules = _rust_modules()
    edges: dict[str, set[str]] = {m: set() for m in modules}
    path_re = re.compile(r"\b((?:crate|super|self)(?:::\w+)+)")
    for module, path in modules.items():
        text = re.sub(r"//.*", "", path.read_text())
        for m in path_re.finditer(text):
            parts = m.group(1).split("::")
            base = ["crate"] if parts[0] == "crate" else module.split("::")
            for p in parts[1:] if parts[0] in ("crate", "self") else parts:
                if p == "super":
                    base = base[:-1]
                else:
                    base.append(p)
            while base and "::".join(base) not in modules:
                base.pop()
            target = "::".join(base)
            if target and not (target == module or target.startswith(module + "::") or module.startswith(target + "::")):
                edges[module].add(target)
    return edges


def _cycle(edges: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        state[n] = 1
        stack.append(n)
        for m in sorted(edges.get(n, ())):
            if state.get(m) == 1:
                return stack[stack.index(m) :] + [m]
            if m not in state and (found := visit(m)):
                return found
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(edges):
        if n not in state and (found := visit(n)):
            return found
    return None


def test_the_crates_modules_depend_one_way() -> None:
    """No loop among the crate's modules (siblings and cousins; a module and its own submodules
    are one room): each depends on the ones below it."""
    edges = _rust_edges()
    assert sum(len(v) for v in edges.values()) > 100  # the parser sees the crate's paths
    assert "crate::bindings::convert" in edges["crate::bindings::hands"]
    assert _cycle(edges) is None, " -> ".join(_cycle(edges) or [])
    # a loop is found: the check is live
    assert _cycle({**edges, "crate::grasp": edges["crate::grasp"] | {"crate::search"}}) is not None


def _python_edges() -> dict[str, set[str]]:
    """pgr_cli module -> the pgr_cli modules it imports (at the top or inside a function)."""
    import ast

    package = REPO / "python" / "pgr_cli"
    modules = {p.stem for p in package.glob("*.py")}
    edges: dict[str, set[str]] = {m: set() for m in modules}
    for path in package.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.level == 1 or (node.module or "").startswith("pgr_cli")):
                base = (node.module or "").removeprefix("pgr_cli").lstrip(".")
                names = [base.split(".")[0]] if base else [a.name for a in node.names]
                edges[path.stem] |= {n for n in names if n in modules and n != path.stem}
            elif isinstance(node, ast.Import):
                edges[path.stem] |= {a.name.split(".")[1] for a in node.names if a.name.startswith("pgr_cli.") and a.name.split(".")[1] in modules}
    return edges


def test_the_python_modules_depend_one_way() -> None:
    """No loop among pgr_cli's modules, imports inside functions included (the package's
    ``__init__`` imports its exports lazily and is left out)."""
    edges = _python_edges()
    edges.pop("__init__", None)
    for e in edges.values():
        e.discard("__init__")
    assert "settings" in edges["api"] and "engine" in edges["cluster_units"]
    assert _cycle(edges) is None, " -> ".join(_cycle(edges) or [])
    assert _cycle({**edges, "schema": edges["schema"] | {"cli"}}) is not None


def test_only_the_adapter_calls_the_core() -> None:
    """pgr_cli.core is the one module that imports the extension (``_core``): every other module
    calls the core through it, so the core's errors are located in one place."""
    import ast

    def imports_core(node: ast.AST) -> bool:
        if isinstance(node, ast.ImportFrom):
            module = (node.module or "").removeprefix("pgr_cli").lstrip(".")
            return module.split(".")[0] == "_core" or (module == "" and any(a.name == "_core" for a in node.names))
        return isinstance(node, ast.Import) and any(a.name.startswith("pgr_cli._core") for a in node.names)

    package = REPO / "python" / "pgr_cli"
    importers = sorted(p.stem for p in package.glob("*.py") if any(imports_core(n) for n in ast.walk(ast.parse(p.read_text()))))
    assert importers == ["core"], importers
    assert imports_core(ast.parse("from . import _core").body[0]) and imports_core(ast.parse("from pgr_cli._core import evaluate").body[0])


def test_every_rust_integration_test_is_built() -> None:
    """Cargo does not discover rust/tests/ (the package root's tests/ is Python's): every file
    there has its [[test]] entry, so none is silently left out of cargo test."""
    import tomllib

    listed = {t["path"] for t in tomllib.loads((REPO / "Cargo.toml").read_text())["test"]}
    files = {f"rust/tests/{p.name}" for p in (REPO / "rust" / "tests").glob("*.rs")}
    assert files and files == listed, (sorted(files - listed), sorted(listed - files))


def test_the_methods_section_6_figures_are_the_reference_tests() -> None:
    """docs/method.md §6 quotes what a faithful implementation gets on the files as they are:
    the figures tests/test_reference.py regenerates (mean % error / % equal, SynGrasp's frame)."""
    from test_reference import SECTION_6

    text = (REPO / "docs" / "method.md").read_text()
    for h, (err, equal) in SECTION_6.items():
        found = re.findall(rf"^\| {h.upper()} \| [\d.]+ \| [\d.]+ \| ([\d.]+) / ([\d.]+) \|$", text, flags=re.M)
        assert found == [(f"{err}", f"{equal}")], (h, found)


def test_the_pre_commit_hooks_are_checks_of_ci() -> None:
    """.pre-commit-config.yaml runs, before a commit, style checks that .ci/run runs too."""
    import yaml

    hooks = [h for repo in yaml.safe_load((REPO / ".pre-commit-config.yaml").read_text())["repos"] for h in repo["hooks"]]
    ci = (REPO / ".ci" / "run").read_text()
    assert len(hooks) >= 3
    for h in hooks:
        assert h["entry"] in ci, h["id"]
