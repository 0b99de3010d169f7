"""Which package may import which: `sim_envs` stands on its own, `aloha_spec` under both (issue 50).

Read from the source with `ast`, so an import inside a function (or one not yet run) counts too.
"""

import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def imported_modules(source: str) -> set[str]:
    """Every absolute module name `source` imports: `import a.b`, `from a.b import c`, at any depth, and
    `importlib.import_module("a.b")` / `__import__("a.b")` with a literal name."""
    names = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
        elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant):
            func = node.func
            called = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
            if called in ("import_module", "__import__") and isinstance(node.args[0].value, str):
                names.add(node.args[0].value)
    return names


def imports_of(package: str) -> dict[str, set[str]]:
    files = sorted((ROOT / package).rglob("*.py"))
    assert files, f"no modules found under {package}/"
    return {str(f.relative_to(ROOT)): imported_modules(f.read_text()) for f in files}


def top_level(names: set[str]) -> set[str]:
    return {name.split(".")[0] for name in names}


def test_the_scan_sees_local_and_dynamic_imports():
    source = (
        "import os\n"
        "def f():\n"
        "    from act_iace.data.episode import write_episode\n"
        "    import importlib; importlib.import_module('sim_envs.scene')\n"
        "class C:\n"
        "    def g(self):\n"
        "        import act_iace.recording as r\n"
        "from . import sibling\n"
    )
    expected = {"os", "importlib", "act_iace.data.episode", "sim_envs.scene", "act_iace.recording"}
    assert imported_modules(source) == expected


def test_sim_envs_imports_nothing_of_act_iace():
    offenders = {f: sorted(n for n in names if n.split(".")[0] == "act_iace")
                 for f, names in imports_of("sim_envs").items()}  # fmt: skip
    assert not {f: n for f, n in offenders.items() if n}
    assert any("aloha_spec" in top_level(names) for names in imports_of("sim_envs").values())


def test_aloha_spec_imports_neither_package_nor_anything_outside_the_standard_library():
    for f, names in imports_of("aloha_spec").items():
        assert not top_level(names) & {"act_iace", "sim_envs"}, f
        assert top_level(names) <= set(sys.stdlib_module_names), (f, names)


def test_the_recorder_sits_on_the_side_that_knows_both():
    names = top_level(imported_modules((ROOT / "act_iace" / "recording.py").read_text()))
    assert {"act_iace", "aloha_spec", "sim_envs"} <= names
    assert not (ROOT / "sim_envs" / "recorder.py").exists()


def test_the_analysis_package_does_not_load_torch():
    """`act_iace.analysis` reads committed results on any machine: importing all of it loads no torch."""
    import subprocess
    import sys

    code = (
        "import importlib, pkgutil, sys, act_iace.analysis as a\n"
        "for m in pkgutil.iter_modules(a.__path__): importlib.import_module('act_iace.analysis.' + m.name)\n"
        "print(sorted(k for k in sys.modules if k == 'torch' or k.startswith('torch.')))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "[]"
