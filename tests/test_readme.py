"""The README cannot rot: its two commands are what CI runs, and every tour command runs."""

import re
import shlex
from pathlib import Path

import pytest

from pyvalidate.cli import main

#: the tour's commands run in order in one folder (later ones use what earlier ones wrote): under
#: pytest-xdist (``--dist loadgroup``, pyproject.toml) they all go to one worker
pytestmark = pytest.mark.xdist_group("readme-tour")

ROOT = Path(__file__).parent.parent
README = (ROOT / "README.md").read_text()
TOUR = [line[2:].split("  #")[0].strip() for line in README.splitlines() if line.startswith("$ pyvalidate ")]


def test_two_commands_and_ci():
    blocks = re.findall(r"```bash\n(.*?)\n```", README, re.S)
    assert blocks[0].strip().endswith("pyvalidate run")
    test_command = blocks[1].strip()
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert test_command in ci


@pytest.fixture(scope="module")
def tour_dir(tmp_path_factory):
    """One folder for the whole tour: later commands use what earlier ones wrote (study -> report)."""
    return tmp_path_factory.mktemp("tour")


def _marks(command: str) -> list[pytest.MarkDecorator]:
    """The tour's FMU commands are ``fmu`` tests, the Dask cluster's start a ``slow`` one."""
    marks = []
    if any(word in command for word in ("build-fmus", "crosscheck", "--source both")):
        marks.append(pytest.mark.fmu)
    if "--workers dask" in command:
        marks.append(pytest.mark.slow)
    return marks


@pytest.mark.parametrize("command", [pytest.param(c, marks=_marks(c), id=c) for c in TOUR])
def test_tour_command_runs(command, tour_dir, monkeypatch, capsys):
    monkeypatch.chdir(tour_dir)
    argv = shlex.split(command)[1:]
    assert main(argv) == 0
    out = capsys.readouterr().out
    # the output shown in the README is what the command prints
    lines = README.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"$ {command}"))
    for line in lines[start + 1:]:
        if line.startswith(("$ ", "```")):
            break
        if line.strip() and line.strip() != "...":
            assert line.rstrip() in out, line
