"""The package's shape (issue 13): no import cycle between its modules, and no private name
(a leading underscore) taken from another of its modules. The repository stands alone
(issue 25): no file cites a file outside it, and every relative link of its Markdown resolves.

Every module of ``cbpd_taichi`` is parsed with ``ast`` (nothing is imported); every import
counts, at module level and inside functions, since a function-level import only defers
a cycle to the first call.
"""

import ast
import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PKG = ROOT / "cbpd_taichi"

# Files outside this rule for now, each with the private names it may still take (module,
# name). solver.py and simulation.py are being split into cbpd_taichi/models/, and report.py
# moves to tools/ (issue 13); empty this table as those land, then drop it.
ALLOWED: dict[str, set] = {}


def module_name(path: Path, root: Path) -> str:
    parts = path.relative_to(root.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules(root: Path = PKG) -> dict:
    """{dotted module name: (path relative to the package's parent, ast tree)} of every module of a package."""
    return {
        module_name(p, root): (p.relative_to(root.parent), ast.parse(p.read_text(), str(p)))
        for p in sorted(root.rglob("*.py"))
    }


def _base(mod: str, is_pkg: bool, node: ast.ImportFrom) -> str:
    """The absolute module an ``ImportFrom`` reads from."""
    if node.level == 0:
        return node.module or ""
    parts = mod.split(".")
    if not is_pkg:
        parts = parts[:-1]
    parts = parts[: len(parts) - (node.level - 1)]
    return ".".join(parts + ([node.module] if node.module else []))


def imports(mods: dict):
    """{module: [(imported package module, name taken or None, line)]} and the local names
    bound to package modules ({module: {local name: package module}})."""
    edges, bound = {}, {}
    for mod, (path, tree) in mods.items():
        is_pkg = path.name == "__init__.py"
        out, names = [], {}
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for a in node.names:
                    if a.name in mods:
                        out.append((a.name, None, node.lineno))
                        if a.asname:
                            names[a.asname] = a.name
            elif isinstance(node, ast.ImportFrom):
                base = _base(mod, is_pkg, node)
                if base not in mods:
                    continue
                for a in node.names:
                    sub = f"{base}.{a.name}"
                    if sub in mods:  # from . import schema: the submodule
                        out.append((sub, None, node.lineno))
                        names[a.asname or a.name] = sub
                    else:
                        out.append((base, a.name, node.lineno))
        edges[mod], bound[mod] = out, names
    return edges, bound


def private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def cycles(graph: dict) -> list:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def private_uses(mods: dict, edges: dict, bound: dict) -> list:
    """(file, module, private name, line) for each private name a module takes from another:
    ``from .x import _y`` and ``x._y`` after ``from . import x``."""
    out = []
    for mod, (path, tree) in mods.items():
        taken = [(t, n, line) for t, n, line in edges[mod] if n and private(n) and t != mod]
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and private(node.attr):
                t = bound[mod].get(node.value.id)
                if t is not None and t != mod:
                    taken.append((t, node.attr, node.lineno))
        out += [(path.as_posix(), t, n, line) for t, n, line in taken]
    return out


def test_the_checks_see_a_cycle_and_a_private_name(tmp_path):
    """The checks on a made-up package: a cycle through a function-level import, a private
    name imported and one read as an attribute; they must be able to fail."""
    pkg = tmp_path / "p"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from . import b\n\n_hidden = 1\n")
    (pkg / "b.py").write_text("def f():\n    from .a import _hidden, b\n    return _hidden\n")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "c.py").write_text("from .. import a as aa\nfrom ..b import f\n\nX = aa._hidden\n")
    mods = modules(pkg)
    assert set(mods) == {"p", "p.a", "p.b", "p.sub", "p.sub.c"}
    edges, bound = imports(mods)
    assert bound["p.sub.c"] == {"aa": "p.a"}
    graph = {m: {t for t, _, _ in e if t != m} for m, e in edges.items()}
    assert cycles(graph) == [["p.a", "p.b"]]
    uses = {(f, n, line) for f, _, n, line in private_uses(mods, edges, bound)}
    assert uses == {("p/b.py", "_hidden", 2), ("p/sub/c.py", "_hidden", 4)}
    assert private("_x") and not private("__version__") and not private("x")


def test_no_import_cycle_between_package_modules():
    mods = modules()
    edges, _ = imports(mods)
    graph = {m: {t for t, _, _ in e if t != m} for m, e in edges.items()}
    found = cycles(graph)
    detail = [
        f"{m} -> {t} (line {line})" for comp in found for m in comp for t, _, line in edges[m] if t in comp and t != m
    ]
    assert not found, "import cycles:\n" + "\n".join(detail)


def test_no_private_name_from_another_module():
    mods = modules()
    uses = private_uses(mods, *imports(mods))
    bad = [f"{f}:{line}: {n} from {t}" for f, t, n, line in uses if (t, n) not in ALLOWED.get(f, set())]
    assert not bad, "private names taken from another module (make them public):\n" + "\n".join(bad)


def test_the_allow_list_holds_only_what_is_still_used():
    """An entry of ALLOWED that no longer matches anything must go."""
    mods = modules()
    used = {(f, t, n) for f, t, n, _ in private_uses(mods, *imports(mods))}
    stale = sorted((f, t, n) for f, names in ALLOWED.items() for t, n in names if (f, t, n) not in used)
    assert not stale, f"remove from ALLOWED: {stale}"


def test_every_subpackage_is_in_the_wheel():
    """Each folder of cbpd_taichi/ with an __init__.py is listed in pyproject's packages (an
    installed copy without it fails at import; a source checkout does not notice)."""
    import tomllib

    root = Path(__file__).resolve().parents[1]
    listed = set(tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {
        "cbpd_taichi." + p.parent.relative_to(root / "cbpd_taichi").as_posix().replace("/", ".")
        for p in (root / "cbpd_taichi").glob("*/__init__.py")
    }
    assert found <= listed, f"add {sorted(found - listed)} to [tool.setuptools] packages in pyproject.toml"


# ---------------------------------------------------------------- the repository stands alone
#: the files whose text is read for citations (tracked ones: ``git ls-files``)
TEXT_SUFFIXES = (".py", ".md", ".yaml", ".yml", ".toml", ".sh", ".txt", ".cfg")
TEXT_NAMES = (".ci/run",)
#: citations of files outside the repository: the project's shared notes and paper, and
#: absolute paths of the machine it was written on (written in pieces, so that this file
#: does not match itself)
OUTSIDE = re.compile(
    "|".join(
        (
            r"\.\./" + "shared",
            "shared/" + "(?:notes|paper)",
            "physics" + r"[ _]notes",
            "physics" + r"\.md",
            "/wo" + "rk/",
        )
    ),
    re.I,
)
#: Markdown files whose relative links must resolve (docs/reproduction/report.md links to
#: the run folders of its output folder, which are not in the repository)
LINKED = ("README.md", "docs/*.md", "scenes/README.md", "tests/README.md")
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")


def tracked_text_files(root: Path = ROOT) -> list:
    """The repository's text files: tracked ones (``git ls-files``), else every file of the
    tree outside .git, build and egg-info folders (a source tree without git)."""
    try:
        names = subprocess.run(
            ["git", "ls-files"], cwd=root, capture_output=True, text=True, check=True, timeout=60
        ).stdout.splitlines()
    except (OSError, subprocess.SubprocessError):
        skip = {".git", "build", "dist", "out", "__pycache__"}
        names = [
            p.relative_to(root).as_posix()
            for p in root.rglob("*")
            if p.is_file() and not skip & set(p.relative_to(root).parts) and ".egg-info" not in p.as_posix()
        ]
    return [root / n for n in sorted(names) if n.endswith(TEXT_SUFFIXES) or n in TEXT_NAMES]


def outside_citations(paths, root: Path = ROOT) -> list:
    """'file:line: text' for each line that cites a file outside the repository."""
    out = []
    for p in paths:
        try:
            text = p.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError):
            continue
        for k, line in enumerate(text.splitlines(), 1):
            if OUTSIDE.search(line):
                out.append(f"{p.relative_to(root).as_posix()}:{k}: {line.strip()}")
    return out


def slug(heading: str) -> str:
    """GitHub's anchor of a Markdown heading: lower case, punctuation dropped, spaces -> '-'."""
    text = re.sub(r"[`*_]|<[^>]+>", "", heading.strip().lower())
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(path: Path) -> set:
    """The anchors of a Markdown file's headings (a repeated heading gets -1, -2, ...)."""
    seen, out, fenced = {}, set(), False
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.startswith("```"):
            fenced = not fenced
        m = None if fenced else re.match(r"#{1,6}\s+(.*?)\s*#*\s*$", line)
        if m:
            s = slug(m.group(1))
            n = seen.get(s, 0)
            seen[s] = n + 1
            out.add(s if n == 0 else f"{s}-{n}")
    return out


def broken_links(paths, root: Path = ROOT) -> list:
    """'file:line: target (why)' for each relative Markdown link (not http(s), mail or a bare
    anchor) whose file does not exist, or whose #anchor is no heading of the Markdown file."""
    out = []
    for p in paths:
        fenced = False
        for k, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1):
            if line.startswith("```"):
                fenced = not fenced
            if fenced:
                continue
            for target in LINK.findall(line):
                if re.match(r"[a-z][a-z0-9+.-]*:", target, re.I):  # http:, https:, mailto:
                    continue
                file, _, frag = target.partition("#")
                dest = (p.parent / file).resolve() if file else p.resolve()
                where = f"{p.relative_to(root).as_posix()}:{k}: {target}"
                if not dest.exists():
                    out.append(f"{where} (no such file)")
                elif frag and dest.suffix == ".md" and frag not in anchors(dest):
                    out.append(f"{where} (no heading #{frag} in {dest.name})")
    return out


def test_the_repository_checks_see_a_citation_and_a_broken_link(tmp_path):
    """The two checks on made-up files: they must be able to fail."""
    (tmp_path / "docs").mkdir()
    planted = tmp_path / "a.py"
    planted.write_text(
        "\n".join(
            (
                "x = 1  # fine: shared, notes, physics, work",
                "# see ../" + "shared/" + "notes/x",
                "# (Physics" + " notes sec. 3)",
                "# /wo" + "rk/main/y",
                "# physics" + ".md",
            )
        )
    )
    assert [c.split(":")[1] for c in outside_citations([planted], tmp_path)] == ["2", "3", "4", "5"]
    (tmp_path / "docs" / "t.md").write_text("# Title\n\n## The stretch form above nu = 1/4\n\n## A\n\n## A\n")
    md = tmp_path / "README.md"
    md.write_text(
        "# Top\n"
        "[ok](docs/t.md) [ok](docs/t.md#the-stretch-form-above-nu--14) [ok](docs/t.md#a-1) "
        "[ok](#top) [ok](https://example.org/x) ![ok](docs)\n"
        "[gone](docs/nothing.md)\n"
        "[bad anchor](docs/t.md#nowhere)\n"
        "```\n[in code](not/checked.md)\n```\n"
    )
    assert [b.split(":")[1] for b in broken_links([md], tmp_path)] == ["3", "4"]


def test_no_file_cites_a_file_outside_the_repository():
    """The repository stands alone: code, scenes, tests, tools and docs cite docs/ (e.g.
    docs/theory.md), never a file outside the repository."""
    files = tracked_text_files()
    assert any(p.name == "theory.md" for p in files)
    found = outside_citations(files)
    assert not found, "cite docs/theory.md (or another file of the repository) instead:\n" + "\n".join(found)


def test_every_relative_link_of_the_docs_resolves():
    files = sorted({p for pattern in LINKED for p in ROOT.glob(pattern)})
    assert ROOT / "README.md" in files and ROOT / "docs" / "theory.md" in files
    bad = broken_links(files)
    assert not bad, "broken links:\n" + "\n".join(bad)


def test_citations_of_docs_sections_name_their_headings():
    """A citation such as ``docs/theory.md, "Failure criteria"`` (in code, scenes, tests or
    docs; split over comment lines or not) names a heading of that file."""
    cited = re.compile(r"docs/(\w+\.md)`?[,:]\s*\"([^\"]+)\"")
    bad = []
    for p in tracked_text_files():
        text = re.sub(r"\s*\n\s*(?:#+\s*)?", " ", p.read_text(encoding="utf-8"))
        for doc, title in cited.findall(text):
            target = ROOT / "docs" / doc
            if not target.is_file() or slug(title) not in anchors(target):
                bad.append(f"{p.relative_to(ROOT).as_posix()}: docs/{doc}, {title!r}")
    assert not bad, "no such section:\n" + "\n".join(bad)


def test_the_wheel_ships_no_benchmarks_folder():
    """The roofline (benchmarks/) is a clone's, not the wheel's: no package of pyproject's
    list is under it, and no module of cbpd_taichi imports it."""
    import tomllib

    root = Path(__file__).resolve().parents[1]
    listed = tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    assert not [p for p in listed if p.split(".")[0] == "benchmarks"]
    for path, tree in modules().values():
        for node in ast.walk(tree):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
            if isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module or ""]
            assert not [n for n in names if n.split(".")[0] == "benchmarks"], f"{path}:{node.lineno}"


def kernel_names(root: Path = PKG) -> set:
    """The names of the functions of a package decorated ``@ti.kernel`` (or ``@kernel``)."""
    out = set()
    for _, tree in modules(root).values():
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef):
                for d in node.decorator_list:
                    if (isinstance(d, ast.Attribute) and d.attr == "kernel") or (
                        isinstance(d, ast.Name) and d.id == "kernel"
                    ):
                        out.add(node.name)
    return out


def kernel_patches(tree: ast.AST, kernels: set) -> list:
    """(line, what) where code swaps a kernel on an object: assigns or deletes an attribute
    named as a kernel (``s._forces_kick = f``), or calls ``setattr``/``delattr`` with a kernel's
    name or with a name computed at run time (which could be any kernel's)."""
    out = []
    for node in ast.walk(tree):
        targets = []
        if isinstance(node, ast.Assign):
            targets = node.targets
        elif isinstance(node, (ast.AugAssign, ast.AnnAssign)):
            targets = [node.target]
        elif isinstance(node, ast.Delete):
            targets = node.targets
        for t in targets:
            if isinstance(t, ast.Attribute) and t.attr in kernels:
                out.append((node.lineno, f"assigns .{t.attr}"))
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in ("setattr", "delattr"):
            name = node.args[1] if len(node.args) > 1 else None
            if not (isinstance(name, ast.Constant) and isinstance(name.value, str)):
                out.append((node.lineno, f"{node.func.id} with a computed name"))
            elif name.value in kernels:
                out.append((node.lineno, f"{node.func.id} of {name.value}"))
    return out


def test_the_kernel_patch_check_sees_a_swap():
    kernels = {"_forces_kick", "_sums"}
    code = (
        "s._forces_kick = timed\n"  # 1
        "setattr(s.m, name, timed)\n"  # 2
        "delattr(s.m, '_sums')\n"  # 3
        "s.kernel_hook = timed\n"  # 4: the solver's hook, not a kernel
        "setattr(s, 'label', 1)\n"  # 5
    )
    assert [line for line, _ in kernel_patches(ast.parse(code), kernels)] == [1, 2, 3]
    assert {"_forces_kick", "_kick_drift", "_sums", "_pairs", "_copy"} <= kernel_names()


def test_no_module_swaps_a_kernel():
    """No module of the package, benchmarks/ or tools/ replaces a kernel on an object (a timer
    or a probe wraps a step's kernels through ``Solver.kernel_hook`` instead)."""
    root = PKG.parent
    kernels = kernel_names()
    bad = []
    for folder in ("cbpd_taichi", "benchmarks", "tools"):
        for p in sorted((root / folder).rglob("*.py")):
            for line, what in kernel_patches(ast.parse(p.read_text(), str(p)), kernels):
                bad.append(f"{p.relative_to(root)}:{line}: {what}")
    assert not bad, "kernels swapped by name (use Solver.kernel_hook):\n" + "\n".join(bad)


# the one place outside cbpd_taichi/models/ that may name models: the bench compares three
# kernels, whose names make its results' keys (ratio_cbpd_over_bond_based), named once
MODEL_NAMES_ALLOWED = {"cbpd_taichi/bench.py": 3}


def model_name_literals(root: Path = PKG) -> dict:
    """{file: [(line, name)]}: the string literals equal to a shipped model's name in the
    package's modules outside cbpd_taichi/models/ (choice lists, ifs on model names)."""
    from cbpd_taichi import models

    names = set(models.SHIPPED)
    out = {}
    for _mod, (path, tree) in modules(root).items():
        if path.parts[1] == "models":
            continue
        hits = [
            (node.lineno, node.value)
            for node in ast.walk(tree)
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and node.value in names
        ]
        if hits:
            out[path.as_posix()] = hits
    return out


def test_models_are_named_only_by_the_registry_and_their_files():
    """A model is chosen through the registry (cbpd_taichi.models): no choice list or ``if`` on
    a model's name in the rest of the package, so that a new model is one file (issue 25)."""
    found = model_name_literals()
    extra = {f: hits for f, hits in found.items() if len(hits) > MODEL_NAMES_ALLOWED.get(f, 0)}
    assert not extra, f"model names written outside cbpd_taichi/models/ (use cbpd_taichi.models): {extra}"


def test_the_model_name_check_sees_a_name(tmp_path):
    pkg = tmp_path / "cbpd_taichi"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "run.py").write_text('def f(mat):\n    return mat.model == "bond_based"\n')
    assert model_name_literals(pkg) == {"cbpd_taichi/run.py": [(2, "bond_based")]}


# --------------------------------------------------------------------------- one source of defaults
# (issue 25): the named defaults of constants.py are assigned there only, and no module writes a
# scene key's default again as a literal (``.get("safety", 0.8)``): it reads the constant
NAMED_DEFAULTS = (
    "TIME_SAFETY",
    "MEMORY_SHARE",
    "BENCH_MEMORY_SHARE",
    "ENERGY_TOLERANCE",
    "ADR_STEPS",
    "DEFAULT_FRAMES",
    "DEFAULT_MAGNIFICATION",
    "DEFAULT_FIELDS",
    "MIN_FRAGMENT",
    "FRAGMENT_DAMAGE",
    "HISTORY_ROWS",
)
# scene keys whose default is a constant (a number, or the first entry of a choice list)
DEFAULTED_KEYS = (
    "safety",
    "adr_steps",
    "energy_tolerance",
    "magnification",
    "min_fragment",
    "fragment_damage",
    "family",
    "plane",
    "calibration",
    "critical_energy",
    "pair_term",
    "bond_energy",
)


def default_literals(root: Path = PKG) -> dict:
    """{file: [(line, what)]}: a named default assigned outside constants.py, or a ``.get(KEY,
    literal)`` of a defaulted scene key."""
    out = {}
    for _mod, (path, tree) in modules(root).items():
        if path.name == "constants.py":
            continue
        hits = []
        for node in ast.walk(tree):
            if isinstance(node, (ast.Assign, ast.AnnAssign)):
                targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                hits += [(node.lineno, t.id) for t in targets if isinstance(t, ast.Name) and t.id in NAMED_DEFAULTS]
            if (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Attribute)
                and node.func.attr == "get"
                and len(node.args) == 2
                and isinstance(node.args[0], ast.Constant)
                and node.args[0].value in DEFAULTED_KEYS
                and isinstance(node.args[1], ast.Constant)
            ):
                hits.append((node.lineno, f'.get("{node.args[0].value}", {node.args[1].value!r})'))
        if hits:
            out[path.as_posix()] = hits
    return out


def test_every_named_default_has_one_source():
    """The time step's safety factor, the memory shares, the energy tolerance and the scene's
    other named defaults are written once, in constants.py (issue 25 item 6)."""
    found = default_literals()
    assert not found, f"defaults written again outside constants.py (import them from there): {found}"
    src = (PKG / "constants.py").read_text()
    for name in NAMED_DEFAULTS:
        assert re.search(rf"^{name} = ", src, re.M), name


def test_the_default_check_sees_a_literal(tmp_path):
    pkg = tmp_path / "cbpd_taichi"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "run.py").write_text('MEMORY_SHARE = 0.9\n\n\ndef f(t):\n    return t.get("safety", 0.8)\n')
    assert default_literals(pkg) == {"cbpd_taichi/run.py": [(1, "MEMORY_SHARE"), (5, '.get("safety", 0.8)')]}


def _unqualified_field_uses(text: str) -> list:
    """The lines that read a field of the solver's ``Reference`` or ``State`` through the solver
    itself (``self.s.u``, ``sv.col``, ``self.sv.X``, ``sv.state[b]``) instead of naming the
    object (``self.s.state.u``, ``sv.ref.col``, ``sv.state.bond[b]``)."""
    from cbpd_taichi.solver import REF_FIELDS, STATE_FIELDS

    names = "|".join((*REF_FIELDS, *STATE_FIELDS))
    field = re.compile(rf"\b(?:self\.s|self\.sv|sv)\.(?:(?:{names})\b|state\b(?!\.))")
    return [ln.strip() for ln in text.splitlines() if field.search(ln)]


def test_the_unqualified_field_check_sees_a_field_read_through_the_solver():
    assert _unqualified_field_uses("        j = sv.col[b]\n        ok = sv.state[b]\n") == [
        "j = sv.col[b]",
        "ok = sv.state[b]",
    ]
    assert _unqualified_field_uses("j = sv.ref.col[b]\nok = self.s.state.bond[b]\nn = sv.n_bonds\n") == []


def test_the_package_names_the_reference_or_the_state_of_every_field_it_reads():
    """Issue 25, item 2: the models, the observables, ADR and the force terms read the specimen's
    fixed data as ``.ref.<name>`` and what a step changes as ``.state.<name>``, so that a reader of
    a model's file sees which is which (``Solver.u`` and the like stay for scripts)."""
    bad = {
        str(p.relative_to(ROOT)): lines
        for p in sorted(PKG.rglob("*.py"))
        if (lines := _unqualified_field_uses(p.read_text()))
    }
    assert not bad, bad


def test_the_solver_gives_every_field_of_its_reference_and_state_by_name():
    """``Solver.<name>`` for each of REF_FIELDS and STATE_FIELDS is a read-only alias of
    ``ref.<name>`` or ``state.<name>``: the two lists and the aliases agree."""
    from cbpd_taichi.solver import REF_FIELDS, STATE_FIELDS, Solver

    for part, names in (("ref", REF_FIELDS), ("state", STATE_FIELDS)):
        for k in names:
            prop = getattr(Solver, k)
            assert isinstance(prop, property) and prop.fset is None and prop.__doc__ == f"``{part}.{k}``", k
