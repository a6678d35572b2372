"""Draw the package layers of ``planner`` and ``rl`` from the code, into docs/architecture.md.

The picture is built from the real import graph (grimp, the library under import-linter):
every import statement, function-level ones included, but not those under
``if TYPE_CHECKING:``. Each module is collapsed to its first-level subpackage
(``planner.solvers.mip.model`` -> ``planner.solvers``, ``rl.sim.kernels.step`` ->
``rl.sim``); a top-level module (``rl.commands``) stays a node of its own, and each root
package's ``__init__`` (the public facade: ``from planner import solve``) is one node,
``planner/__init__`` or ``rl/__init__``. Nodes are ordered by the layer lists of the
``[tool.importlinter]`` contracts in pyproject.toml.

Solid arrows are static imports, the ones import-linter checks. Dashed arrows are
``importlib.import_module("...")`` calls with a literal name, which no import checker sees
(the hybrid solver loads :mod:`rl` that way); a thick arrow marks an import that runs
against the layer order (``lint-imports`` fails on it).

Usage::

    .venv/bin/python tools/architecture.py            # rewrite the picture, print a summary
    .venv/bin/python tools/architecture.py --check    # exit 1 if the doc is out of date
    .venv/bin/python tools/architecture.py --edges    # also list each dependency's imports
"""

from __future__ import annotations

import argparse
import ast
import sys
import tomllib
from collections import Counter
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parent.parent
PYPROJECT = REPO / "pyproject.toml"
DOC = REPO / "docs" / "architecture.md"
BEGIN = "<!-- architecture:begin -->"
END = "<!-- architecture:end -->"
COMMAND = ".venv/bin/python tools/architecture.py"
DEFAULT_ROOTS = ("planner", "rl")


@dataclass(frozen=True)
class Layers:
    """Where each node sits: its root's layer list, top (0) to bottom."""

    index: Mapping[str, int]
    #: nodes that share a layer and must not import each other (``a | b``)
    independent: frozenset[frozenset[str]]

    def rank(self, node: str) -> int:
        """The node's layer; the facade above every layer, unlisted nodes below them."""
        if "." not in node:
            return -1
        return self.index.get(node, len(self.index) + 1)

    def breaks(self, importer: str, imported: str) -> bool:
        """Whether ``importer -> imported`` runs against the layer order of one root."""
        if importer.split(".")[0] != imported.split(".")[0]:
            return False
        if importer not in self.index or imported not in self.index:
            return False
        up, down = self.index[importer], self.index[imported]
        return up > down or frozenset((importer, imported)) in self.independent


@dataclass(frozen=True)
class Edge:
    importer: str
    imported: str
    imports: int
    runtime: bool


def load_config(path: Path = PYPROJECT) -> tuple[tuple[str, ...], Layers]:
    """The root packages and the layer order of ``[tool.importlinter]`` in pyproject.toml."""
    with path.open("rb") as fh:
        linter: dict[str, Any] = tomllib.load(fh).get("tool", {}).get("importlinter", {})
    roots = tuple(sorted(linter.get("root_packages", DEFAULT_ROOTS)))
    index: dict[str, int] = {}
    independent: set[frozenset[str]] = set()
    for contract in linter.get("contracts", []):
        if contract.get("type") != "layers":
            continue
        containers = [c for c in contract.get("containers", []) if c in roots] or [""]
        for container in containers:
            for depth, layer in enumerate(contract.get("layers", [])):
                names = _layer_names(str(layer), container)
                for name in names:
                    index.setdefault(name, depth)
                if "|" in str(layer):
                    independent.update(frozenset((a, b)) for a in names for b in names if a < b)
    return roots, Layers(index, frozenset(independent))


def _layer_names(layer: str, container: str) -> list[str]:
    """``"(solvers) | plotting : x"`` in container ``planner`` -> ``planner.solvers``, ..."""
    parts = layer.replace(":", "|").split("|")
    names = [p.strip().strip("()").strip() for p in parts]
    return [f"{container}.{n}" if container else n for n in names if n]


def node_of(module: str) -> str:
    """The node a module belongs to: its first-level subpackage, or the root's facade."""
    return ".".join(module.split(".")[:2])


def static_imports(roots: Sequence[str]) -> Counter[tuple[str, str]]:
    """Import statements between modules of ``roots`` (TYPE_CHECKING blocks left out)."""
    import grimp

    graph = grimp.build_graph(*roots, exclude_type_checking_imports=True, cache_dir=None)
    counts: Counter[tuple[str, str]] = Counter()
    for importer in sorted(graph.modules):
        for imported in sorted(graph.find_modules_directly_imported_by(importer)):
            details = graph.get_import_details(importer=importer, imported=imported)
            counts[(importer, imported)] += max(len(details), 1)
    return counts


def runtime_imports(roots: Sequence[str]) -> Counter[tuple[str, str]]:
    """``importlib.import_module("name")`` calls with a literal name inside ``roots``."""
    counts: Counter[tuple[str, str]] = Counter()
    for module, path in _module_files(roots):
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for call in ast.walk(tree):
            if not isinstance(call, ast.Call) or not call.args:
                continue
            func = call.func
            name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
            arg = call.args[0]
            if name != "import_module" or not isinstance(arg, ast.Constant):
                continue
            target = arg.value
            if isinstance(target, str) and target.split(".")[0] in roots:
                counts[(module, target)] += 1
    return counts


def _module_files(roots: Sequence[str]) -> Iterator[tuple[str, Path]]:
    """``(module, file)`` for every module of ``roots``; like grimp, only inside packages
    (a folder without ``__init__.py`` is not one)."""
    for root in roots:
        for path in sorted((REPO / root).rglob("*.py")):
            folders = path.relative_to(REPO).parents[:-1]  # the file's folders up to root
            if not all((REPO / folder / "__init__.py").is_file() for folder in folders):
                continue
            parts = path.relative_to(REPO).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            yield ".".join(parts), path


def collapse(
    static: Mapping[tuple[str, str], int], runtime: Mapping[tuple[str, str], int]
) -> list[Edge]:
    """Node-level edges: a static one wherever a static import exists, else a runtime one."""
    counts: dict[tuple[str, str], list[int]] = {}
    for kind, imports in enumerate((static, runtime)):
        for (importer, imported), n in imports.items():
            key = (node_of(importer), node_of(imported))
            if key[0] != key[1]:
                counts.setdefault(key, [0, 0])[kind] += n
    return [Edge(a, b, s or r, runtime=s == 0) for (a, b), (s, r) in sorted(counts.items())]


def package_nodes(roots: Sequence[str]) -> list[str]:
    """Every node that exists on disk: facades, first-level packages and modules."""
    nodes: set[str] = set()
    for module, _ in _module_files(roots):
        nodes.add(node_of(module))
    return sorted(nodes)


def _label(node: str, layers: Layers) -> str:
    root, _, rest = node.partition(".")
    if not rest:
        return f"{root}/__init__ (facade)"
    name = f"{rest}/" if (REPO / root / rest).is_dir() else f"{rest}.py"
    return name if node in layers.index else f"{name} (in no layer)"


def _node_id(node: str) -> str:
    return node.replace(".", "_")


def mermaid(
    roots: Sequence[str], nodes: Iterable[str], edges: Sequence[Edge], layers: Layers
) -> str:
    """The flowchart: one subgraph per root, nodes by layer, one arrow per dependency."""
    lines = ["flowchart TB"]
    all_nodes = sorted(set(nodes) | {e.importer for e in edges} | {e.imported for e in edges})
    for root in roots:
        lines.append(f'  subgraph sg_{root}["{root}"]')
        lines.append("    direction TB")
        mine = [n for n in all_nodes if n.split(".")[0] == root]
        for node in sorted(mine, key=lambda n: (layers.rank(n), n)):
            lines.append(f'    {_node_id(node)}["{_label(node, layers)}"]')
        lines.append("  end")
    thick: list[int] = []
    for number, edge in enumerate(edges):
        a, b = _node_id(edge.importer), _node_id(edge.imported)
        if edge.runtime:
            lines.append(f"  {a} -. import_module .-> {b}")
        elif layers.breaks(edge.importer, edge.imported):
            lines.append(f"  {a} == breaks layers ==> {b}")
            thick.append(number)
        else:
            lines.append(f"  {a} --> {b}")
    facades = sorted(_node_id(n) for n in all_nodes if "." not in n)
    if facades:
        lines.append("  classDef facade stroke-dasharray: 4 3")
        lines.append(f"  class {','.join(facades)} facade")
    if thick:
        lines.append(f"  linkStyle {','.join(map(str, thick))} stroke:#c00,stroke-width:3px")
    return "\n".join(lines)


def block(picture: str) -> str:
    """What goes between the markers in docs/architecture.md."""
    return "\n".join(
        [
            BEGIN,
            f"<!-- generated from the import graph by `{COMMAND}`: do not edit -->",
            "",
            "```mermaid",
            picture,
            "```",
            "",
            END,
        ]
    )


def splice(doc: str, new_block: str) -> str:
    """``doc`` with everything from BEGIN to END replaced by ``new_block``."""
    start, end = doc.find(BEGIN), doc.find(END)
    if start < 0 or end < start:
        raise ValueError(f"markers {BEGIN} ... {END} not found")
    return doc[:start] + new_block + doc[end + len(END) :]


def docstring_line(path: Path) -> str:
    """A module docstring's summary: its first paragraph on one line ('' when it has none)."""
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
    return " ".join(doc.strip().split("\n\n")[0].split())


def summaries(roots: Sequence[str]) -> list[tuple[str, str]]:
    """``(folder, docstring summary)`` for every package, and each top-level module."""
    rows: list[tuple[str, str]] = []
    for root in roots:
        for init in sorted((REPO / root).rglob("__init__.py")):
            folder = init.parent.relative_to(REPO).as_posix() + "/"
            rows.append((folder, docstring_line(init)))
        for path in sorted((REPO / root).glob("*.py")):
            if path.name != "__init__.py":
                rows.append((path.relative_to(REPO).as_posix(), docstring_line(path)))
    return sorted(rows)


def build() -> tuple[str, list[Edge], tuple[str, ...]]:
    """The generated block, its edges and the root packages."""
    roots, layers = load_config()
    sys.path.insert(0, str(REPO))  # the checkout's packages, whatever is installed
    edges = collapse(static_imports(roots), runtime_imports(roots))
    picture = mermaid(roots, package_nodes(roots), edges, layers)
    return block(picture), edges, roots


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--check", action="store_true", help="exit 1 if the doc is out of date")
    parser.add_argument("--edges", action="store_true", help="list the imports per dependency")
    args = parser.parse_args(argv)

    new_block, edges, roots = build()
    doc = DOC.read_text(encoding="utf-8") if DOC.exists() else ""
    try:
        updated = splice(doc, new_block)
    except ValueError as err:
        print(f"{DOC.relative_to(REPO)}: {err}", file=sys.stderr)
        return 1
    if args.check:
        if updated != doc:
            print(f"{DOC.relative_to(REPO)} is out of date: run {COMMAND}", file=sys.stderr)
            return 1
        print(f"{DOC.relative_to(REPO)}: the picture matches the import graph")
        return 0

    width = max(len(folder) for folder, _ in summaries(roots))
    for folder, line in summaries(roots):
        print(f"{folder:<{width}}  {line or '(no docstring)'}")
    if args.edges:
        print()
        for edge in edges:
            kind = "import_module call" if edge.runtime else "import"
            plural = "s" if edge.imports != 1 else ""
            print(f"{edge.importer} -> {edge.imported}: {edge.imports} {kind}{plural}")
    if updated != doc:
        DOC.write_text(updated, encoding="utf-8")
        print(f"\nwrote {DOC.relative_to(REPO)}")
    else:
        print(f"\n{DOC.relative_to(REPO)} already up to date")
    return 0


if __name__ == "__main__":
    sys.exit(main())
