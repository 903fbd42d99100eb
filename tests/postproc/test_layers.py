"""The package's layers (postproc/soilbag/__init__.py): model, io, analysis,
presentation, studies, each importing only the layers before it, and the front
door `python3 -m soilbag COMMAND` answering --help for every command."""
from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "postproc" / "soilbag"
LAYERS = ["model", "io", "analysis", "presentation", "studies"]


def _imports(path: Path) -> set[str]:
    """The soilbag layers a module imports (relative imports resolved)."""
    tree = ast.parse(path.read_text())
    layer = path.parent.name
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level == 1:
                out.add(layer)
            elif node.level == 2 and node.module:
                out.add(node.module.split(".")[0])
            elif node.level == 0 and node.module and node.module.startswith("soilbag."):
                out.add(node.module.split(".")[1])
        elif isinstance(node, ast.Import):
            out |= {a.name.split(".")[1] for a in node.names if a.name.startswith("soilbag.")}
    return out


def test_every_module_is_in_a_layer():
    loose = [p.name for p in PACKAGE.glob("*.py") if p.name not in ("__init__.py", "__main__.py")]
    assert loose == []
    assert sorted(p.name for p in PACKAGE.iterdir() if p.is_dir() and p.name != "__pycache__") == \
        sorted(LAYERS + ["data"])


@pytest.mark.parametrize("layer", LAYERS)
def test_imports_point_one_way(layer):
    allowed = set(LAYERS[: LAYERS.index(layer) + 1])
    for path in sorted((PACKAGE / layer).glob("*.py")):
        bad = _imports(path) - allowed
        assert not bad, f"{layer}/{path.name} imports {sorted(bad)}, a layer after {layer}"


def test_the_front_door_answers_help_for_every_command(capsys):
    from soilbag.__main__ import main
    assert main(["--help"]) == 0
    commands = [l.split()[0] for l in capsys.readouterr().out.split("commands:")[1].splitlines() if l.strip()]
    assert {"run", "generate", "deck", "post", "compare"} <= set(commands)
    for c in commands:
        with pytest.raises(SystemExit) as e:
            main([c, "--help"])
        assert e.value.code == 0, c
        assert capsys.readouterr().out.startswith(f"usage: python3 -m soilbag {c}")
    assert main(["no-such-command"]) == 2
    assert "unknown command 'no-such-command'" in capsys.readouterr().err


def test_the_front_door_runs_as_a_module():
    res = subprocess.run([sys.executable, "-m", "soilbag", "--help"], capture_output=True, text=True,
                         env={"PYTHONPATH": str(PACKAGE.parent), "PATH": "/usr/bin:/bin"})
    assert res.returncode == 0 and "post " in res.stdout and "compare " in res.stdout
