"""House rules of the package's source, read from its syntax trees: what a maintainer should not have to
police by review (private names stay private, the numba options live in one module, functions and modules
stay small enough to read)."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "quadroar_mj"
SOURCES = sorted(PACKAGE.rglob("*.py"))

#: Outside the numba kernels (whose loops are written out for speed), a function reads on one screen.
MAX_FUNCTION_LINES = 80
#: A module does one job.
MAX_MODULE_LINES = 500
#: Modules over MAX_MODULE_LINES, with their size when the rule came in: a ratchet (empty now: the last,
#: sweeps.py and maneuvers.py, are the sweeps package and maneuvers.py with planner.py). A listed module
#: may only shrink; once under the limit it must leave the list, and no new one may join it.
OVER_MODULE_LINES: dict[str, int] = {}
#: Functions still over MAX_FUNCTION_LINES, likewise (none: the last, mj.run.integrate at 132 lines, is
#: mj.accuracy.Refinement's methods now).
OVER_FUNCTION_LINES: dict[str, int] = {}


def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(), filename=str(path))


def _name(path: Path) -> str:
    return path.relative_to(PACKAGE).as_posix()


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _is_kernel(node: ast.FunctionDef) -> bool:
    """A numba kernel: decorated by the package's jit module (or compiled from it as a C entry point)."""
    return any("jit." in ast.unparse(d) or "native_entry" in ast.unparse(d) for d in node.decorator_list)


def _module_aliases(tree: ast.Module) -> set[str]:
    """Names bound to the package's own modules by relative imports (``from . import fluid as fluids``)."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level > 0:
            for alias in node.names:
                if node.module is None or alias.name[:1].islower():
                    out.add(alias.asname or alias.name)
    return out


@pytest.mark.parametrize("path", SOURCES, ids=_name)
def test_no_private_name_is_imported_or_used_from_another_module(path):
    tree = _tree(path)
    aliases = _module_aliases(tree)
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level > 0:
            bad = [a.name for a in node.names if _private(a.name)]
            assert not bad, f"{_name(path)}:{node.lineno} imports the private {bad} from .{node.module or ''}"
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases:
            assert not _private(node.attr), f"{_name(path)}:{node.lineno} uses {node.value.id}.{node.attr}"


def test_the_check_finds_a_private_name_used_across_modules(tmp_path):
    """Negative control: the rule above fires on both forms."""
    tree = ast.parse("from .resistance import _hidden\nfrom . import stokes\nstokes._cholesky(L)\n")
    aliases = _module_aliases(tree)
    imports = [a.name for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) for a in n.names if _private(a.name)]
    uses = [n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute) and n.value.id in aliases]
    assert imports == ["_hidden"] and uses == ["_cholesky"]


@pytest.mark.parametrize("path", SOURCES, ids=_name)
def test_numba_options_are_spelled_only_in_the_jit_module(path):
    """quadroar_mj.jit holds the options and the fastmath policy; every kernel goes through it."""
    if _name(path) == "jit.py":
        return
    for node in ast.walk(_tree(path)):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "numba":
            assert node.attr not in ("njit", "jit", "cfunc", "vectorize", "guvectorize"), (
                f"{_name(path)}:{node.lineno}: numba.{node.attr}; use quadroar_mj.jit"
            )
        if isinstance(node, ast.Call) and ast.unparse(node.func) != "jit.kernel":
            options = {k.arg for k in node.keywords} & {"fastmath", "nogil", "error_model"}
            assert not options, f"{_name(path)}:{node.lineno}: {options} are jit's to set"


def _sizes():
    modules, functions = {}, {}
    for path in SOURCES:
        tree, name = _tree(path), _name(path)
        modules[name] = len(path.read_text().splitlines())
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and not _is_kernel(node):
                functions.setdefault(f"{name}:{node.name}", 0)
                functions[f"{name}:{node.name}"] = max(
                    functions[f"{name}:{node.name}"], node.end_lineno - node.lineno + 1
                )
    return modules, functions


def test_modules_and_functions_stay_small():
    modules, functions = _sizes()
    over = {k: n for k, n in modules.items() if n > MAX_MODULE_LINES}
    assert set(over) <= set(OVER_MODULE_LINES), f"modules over {MAX_MODULE_LINES} lines: split them: {over}"
    long = {k: n for k, n in functions.items() if n > MAX_FUNCTION_LINES}
    assert set(long) <= set(OVER_FUNCTION_LINES), f"functions over {MAX_FUNCTION_LINES} lines: {long}"
    for table, sizes in ((OVER_MODULE_LINES, over), (OVER_FUNCTION_LINES, long)):
        for key, size in table.items():
            assert key in sizes, f"{key} is within the limit now: take it off the list"
            assert sizes[key] <= size, f"{key} grew from {size} to {sizes[key]} lines; it may only shrink"


def test_cached_kernels_are_dropped_when_any_kernel_module_changes(tmp_path):
    """numba checks a cached kernel against its own file only; jit.refresh_cache drops every cached kernel
    of the tree when a module that defines or calls kernels changed (not for other modules), once."""
    from quadroar_mj import jit

    (tmp_path / "kernels.py").write_text("from . import jit\n\n@jit.kernel\ndef f(x):\n    return x\n")
    (tmp_path / "words.py").write_text("TEXT = 'no kernels here'\n")
    (tmp_path / "sub" / "__pycache__").mkdir(parents=True)
    cached = [
        tmp_path / "sub" / "__pycache__" / "m.f-1.py311.nbi",
        tmp_path / "sub" / "__pycache__" / "m.f-1.py311.1.nbc",
    ]

    def compile_():
        for path in cached:
            path.write_bytes(b"x")

    compile_()
    assert jit.refresh_cache(tmp_path) and not any(p.exists() for p in cached)  # no mark yet: dropped
    compile_()
    assert not jit.refresh_cache(tmp_path) and all(p.exists() for p in cached)  # unchanged: kept
    (tmp_path / "words.py").write_text("TEXT = 'still none'\n")
    assert not jit.refresh_cache(tmp_path) and all(p.exists() for p in cached)
    (tmp_path / "kernels.py").write_text("from . import jit\n\n@jit.kernel\ndef f(x):\n    return 2 * x\n")
    assert jit.refresh_cache(tmp_path) and not any(p.exists() for p in cached)  # a kernel changed: dropped
    compile_()
    assert not jit.refresh_cache(tmp_path) and all(p.exists() for p in cached)
    # the package's own mark is the digest of its sources as they are now (it was refreshed on import)
    assert (jit.PACKAGE / "__pycache__" / jit.CACHE_MARK).read_text().strip() == jit.sources_digest()


def _is_scalar_constant(node: ast.expr) -> bool:
    """0.0, -1, np.nan, math.inf: a value numba broadcasts into a slice without a shape check."""
    if isinstance(node, ast.UnaryOp):
        node = node.operand
    return isinstance(node, ast.Constant) or ast.unparse(node) in ("np.nan", "np.inf", "math.nan", "math.inf")


def _slice_copies(tree: ast.Module) -> list[str]:
    """Array copies into slices inside kernels (``a[:, j] = b``, ``a[1:] = b[3:]``): numba compiles a
    formatted shape-mismatch message for each, about 5 s of string code in every fresh process. A slice
    filled with a constant (``a[:] = 0.0``, ``np.nan``) compiles no message and is allowed."""
    out = []
    for fn in ast.walk(tree):
        if not (isinstance(fn, ast.FunctionDef) and _is_kernel(fn)):
            continue
        for node in ast.walk(fn):
            if not isinstance(node, ast.Assign) or _is_scalar_constant(node.value):
                continue
            for target in node.targets:
                if isinstance(target, ast.Subscript) and any(isinstance(n, ast.Slice) for n in ast.walk(target)):
                    out.append(f"{fn.name}:{node.lineno}: {ast.unparse(node)}")
    return out


@pytest.mark.parametrize("path", SOURCES, ids=_name)
def test_kernels_copy_arrays_by_loops_not_into_slices(path):
    """A first run compiles every kernel it touches: the kernels keep out the code that costs most to
    compile and does no work (docs/architecture.md)."""
    assert not _slice_copies(_tree(path)), f"{_name(path)}: write these copies as loops"


def test_the_check_finds_a_slice_copy_in_a_kernel():
    source = "@jit.kernel\ndef f(a, b):\n    a[:] = -np.inf\n    a[1:] = b[3:]\n\ndef g(a, b):\n    a[1:] = b\n"
    assert _slice_copies(ast.parse(source)) == ["f:4: a[1:] = b[3:]"]
