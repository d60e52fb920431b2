"""The rules the house keeps (docs/architecture.md), checked on the source itself.

* No import inside a function, except of an optional heavy dependency (matplotlib, imageio,
  PIL, Dask's distributed; pytest under pytest), which carries a comment saying why.
* No cycle among the modules' imports.
* No private name imported from another module; no library module imports a command.
* Every package folder is listed in pyproject.toml, so a wheel holds what the editable
  install sees.
* One definition of each constant: no module-level constant with the same name and value in
  two modules.
"""

from __future__ import annotations

import ast
import tomllib
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
PACKAGE_DIRS = PYPROJECT["tool"]["setuptools"]["package-dir"]
#: Imported late on purpose (optional extras, or slow and needed by one function only).
LATE_OK = ("matplotlib", "imageio", "PIL", "pytest", "distributed")


def _modules() -> dict[str, Path]:
    """Every module of the project: dotted name -> file."""
    out = {}
    for package, folder in PACKAGE_DIRS.items():
        base = ROOT / folder
        for path in base.rglob("*.py"):
            rel = path.relative_to(base).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            # gaitcore/ holds gaitcore.commands too; the other roots are subpackages.
            name = ".".join([package, *parts])
            if package == "gaitcore" and parts and parts[0] in ("hdl", "golden", "cosim", "sim"):
                continue
            out[name] = path
    return out


MODULES = _modules()


def _resolve(module: str, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    is_pkg = MODULES[module].name == "__init__.py"
    parts = module.split(".")
    base = parts if is_pkg else parts[:-1]
    base = base[:len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _imports(module: str):
    """(node, imported module, names, at top level) of every import in ``module``."""
    tree = ast.parse(MODULES[module].read_text())
    top = {id(n) for n in tree.body}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node, alias.name, [], id(node) in top
        elif isinstance(node, ast.ImportFrom):
            yield node, _resolve(module, node), [a.name for a in node.names], id(node) in top


def test_the_module_list_is_complete():
    assert "gaitcore.cosim.verify.simulators" in MODULES
    assert "gaitcore.commands.train" in MODULES
    assert "gaitcore.hdl.learner" in MODULES


def test_no_import_inside_a_function():
    bad = []
    for module in MODULES:
        lines = MODULES[module].read_text().splitlines()
        for node, target, _, at_top in _imports(module):
            if at_top or target == "__future__":
                continue
            if target.split(".")[0] in LATE_OK:
                said = "#" in lines[node.lineno - 1] or "#" in lines[node.lineno - 2] \
                    or '"""' in lines[node.lineno - 2]
                if not said:
                    bad.append(f"{module}:{node.lineno} imports {target} late without a "
                               f"comment saying why")
                continue
            bad.append(f"{module}:{node.lineno} imports {target} inside a function")
    assert not bad, "\n".join(bad)


def test_no_import_cycle():
    graph = defaultdict(set)
    for module in MODULES:
        for _, target, names, at_top in _imports(module):
            if not at_top:
                continue
            for dep in [target] + [f"{target}.{n}" for n in names]:
                if dep in MODULES and dep != module:
                    graph[module].add(dep)
    # Tarjan's strongly connected components.
    index, low, stack, on, cycles, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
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
                cycles.append(sorted(comp))

    for v in list(MODULES):
        if v not in index:
            visit(v)
    assert not cycles, f"import cycles: {cycles}"


def test_no_private_name_across_modules_and_no_library_imports_a_command():
    bad = []
    for module in MODULES:
        for node, target, names, _ in _imports(module):
            if target.startswith("gaitcore"):
                bad += [f"{module}:{node.lineno} imports the private {target}.{n}"
                        for n in names if n.startswith("_")]
            library = not module.startswith(("gaitcore.commands", "gaitcore.cli",
                                              "gaitcore.__main__"))
            if library and target.startswith(("gaitcore.commands", "gaitcore.cli")):
                bad.append(f"{module}:{node.lineno} (library) imports the command {target}")
    assert not bad, "\n".join(bad)


def test_every_package_is_listed_in_pyproject():
    listed = set(PYPROJECT["tool"]["setuptools"]["packages"])
    found = {name for name, path in MODULES.items() if path.name == "__init__.py"}
    assert found == listed, f"missing: {sorted(found - listed)}, stale: {sorted(listed - found)}"


def test_one_definition_of_each_constant():
    seen = defaultdict(list)
    for module, path in MODULES.items():
        for node in ast.parse(path.read_text()).body:
            if isinstance(node, (ast.Assign, ast.AnnAssign)):
                targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                for t in targets:
                    if isinstance(t, ast.Name) and t.id.isupper() and node.value is not None:
                        try:
                            value = ast.literal_eval(node.value)
                        except ValueError:
                            continue
                        seen[t.id, repr(value)].append(module)
    twice = {k[0]: v for k, v in seen.items() if len(v) > 1}
    assert not twice, f"constants defined more than once: {twice}"
