import ast
import importlib
import pkgutil
import subprocess
import sys

import toeid
import toeid_cli.main


def _all_modules() -> list[str]:
    names = ["toeid"]
    for info in pkgutil.walk_packages(toeid.__path__, "toeid."):
        names.append(info.name)
    return names


def test_every_all_name_resolves():
    for name in _all_modules():
        module = importlib.import_module(name)
        for attr in getattr(module, "__all__", []):
            assert hasattr(module, attr), f"{name}.__all__ lists missing {attr}"


def test_every_all_has_no_duplicates():
    # Order is enforced by ruff (RUF022); here only that nothing is listed twice.
    for name in _all_modules():
        exported = list(getattr(importlib.import_module(name), "__all__", []))
        assert len(exported) == len(set(exported)), f"{name}.__all__ lists a name twice"


def test_cli_import_stays_light():
    code = (
        "import sys, toeid_cli.main; "
        "heavy = [m for m in ('cv2', 'matplotlib', 'pinocchio', 'scipy', 'pandas') if m in sys.modules]; "
        "print(','.join(heavy))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"toeid --help imports {out.stdout.strip()}"


def test_library_never_prints_or_exits():
    for name in _all_modules():
        module = importlib.import_module(name)
        path = getattr(module, "__file__", None)
        if not path:
            continue
        with open(path, encoding="utf-8") as fh:
            tree = ast.parse(fh.read())
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
                assert node.func.id != "print", f"{name} calls print()"
            if isinstance(node, ast.Attribute) and node.attr in ("exit", "show"):
                owner = node.value
                if isinstance(owner, ast.Name) and owner.id in ("sys", "plt"):
                    raise AssertionError(f"{name} calls {owner.id}.{node.attr}")


def test_version_and_help_answer():
    from typer.testing import CliRunner

    runner = CliRunner()
    res = runner.invoke(toeid_cli.main.app, ["--version"])
    assert res.exit_code == 0 and toeid.__version__ in res.output
    res = runner.invoke(toeid_cli.main.app, ["--help"])
    assert res.exit_code == 0 and "Usage" in res.output
