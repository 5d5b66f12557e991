"""The layers of the package: the trusted core imports alone, imports point down, nothing private crosses."""

import ast
import subprocess
import sys
from pathlib import Path

import rawsafe

ROOT = Path(rawsafe.__file__).parent
HEAVY = ("cvxpy", "scipy", "sympy", "matplotlib", "clarabel", "scs", "hypothesis", "tqdm", "ompl", "distributed")
#: what the trusted core may load besides itself
CORE_ALLOWED = {"rawsafe", "rawsafe._compat", "rawsafe.errors", "rawsafe.tolerances"}
#: layer of each top-level part; a module imports only from lower layers and from its own subpackage
LAYERS = {"errors": 0, "tolerances": 0, "modes": 0, "_extras": 0, "_compat": 0, "_jit": 0, "parallel": 0, "__init__": 0,
          "__main__": 9, "core": 1, "signing": 1, "world": 2, "filter": 3, "io": 4, "planning": 5, "viz": 6,
          "experiments": 7, "testing": 7, "ompl": 7, "audit": 7, "shield": 6, "cli": 8}


def loaded_after(code: str) -> list[str]:
    out = subprocess.run([sys.executable, "-c", f"import sys\n{code}\nprint(','.join(sorted(sys.modules)))"],
                         capture_output=True, text=True, check=True)
    return out.stdout.strip().split(",")


def test_importing_the_core_loads_only_the_core_and_numpy():
    before = set(loaded_after("pass"))   # what the interpreter loads by itself (site hooks)
    for code in ("import rawsafe.core",
                 "from rawsafe import Ellipse, Footprint, Pose, LineMotion, ArcMotion, check_step, check_transition, "
                 "check_motion, safe_duration, certificate, verify_certificate, KnownFree"):
        mods = loaded_after(code)
        ours = {m for m in mods if m.startswith("rawsafe")}
        assert ours - CORE_ALLOWED <= {m for m in ours if m.startswith("rawsafe.core")}, sorted(ours)
        assert not [m for m in HEAVY if m in mods], code
        third_party = {m.split(".")[0] for m in set(mods) - before} - set(sys.stdlib_module_names)
        assert third_party <= {"rawsafe", "numpy"}, third_party


def test_importing_the_package_loads_nothing_heavy():
    mods = loaded_after("import rawsafe")
    assert [m for m in mods if m.startswith("rawsafe")] == ["rawsafe", "rawsafe._compat"]
    assert "numpy" not in mods


def test_core_sources_import_only_numpy_and_the_standard_library():
    for path in (ROOT / "core").glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.split(".")[0]
                assert top == "numpy" or top in sys.stdlib_module_names, (path.name, name)


def _imports():
    """(importing module, imported module, imported names) for every import in the package."""
    for path in ROOT.rglob("*.py"):
        rel = path.relative_to(ROOT).with_suffix("")
        parts = list(rel.parts)
        package = parts[:-1] if parts[-1] != "__init__" else parts[:-1]
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level > 0:
                base = package[: len(package) - (node.level - 1)] if node.level > 1 else package
                target = base + (node.module.split(".") if node.module else [])
                for alias in node.names:
                    yield parts, target, alias.name


def _layer(parts):
    return LAYERS[parts[0]] if parts else 0


def test_imports_point_down_and_no_private_name_crosses_a_subpackage():
    for source, target, name in _imports():
        if not target:
            continue
        same = source[0] == target[0] or _layer(source) == _layer(target) == 0   # the vocabulary modules
        assert same or _layer(target) < _layer(source), f"{'.'.join(source)} imports {'.'.join(target)}"
        if not same and len(source) > 1:
            private = name.startswith("_") or any(p.startswith("_") and p != "__init__" for p in target[1:])
            assert not private, f"{'.'.join(source)} imports {name} from {'.'.join(target)}"


def test_no_import_cycle_between_modules():
    graph: dict[str, set[str]] = {}
    modules = {".".join(p.relative_to(ROOT).with_suffix("").parts) for p in ROOT.rglob("*.py")}
    for source, target, name in _imports():
        src = ".".join(source)
        for cand in (".".join(target + [name]), ".".join(target), ".".join(target + ["__init__"])):
            if cand in modules and cand != src:
                graph.setdefault(src, set()).add(cand)
                break
    state: dict[str, int] = {}

    def visit(node, stack):
        state[node] = 1
        for nxt in graph.get(node, ()):
            if nxt.endswith("__init__") or node.endswith("__init__"):
                continue   # a package re-exporting its modules is not a cycle
            assert state.get(nxt) != 1, " -> ".join([*stack, node, nxt])
            if nxt not in state:
                visit(nxt, [*stack, node])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [])


def test_old_import_paths_still_work():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        from rawsafe.monitor import check_step  # noqa: F401
        from rawsafe.planner import run_episode  # noqa: F401
        from rawsafe.strategies import scenarios  # noqa: F401
