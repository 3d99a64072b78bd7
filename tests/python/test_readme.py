"""The README's Python snippets run as printed and print what it shows.

Each ```python block of README.md is followed by the ```text block of what it
prints; this runs every block on its own, in an empty folder outside the
repository with SINGLETRACK_FMU and SINGLETRACK_FMU3 naming the packaged
archives (FMI 2.0 and FMI 3.0), SINGLETRACK_SYSTEMS the folder of the
systems (target/system/) and SINGLETRACK_EXAMPLES the repository's
examples/ (for the batch runner), and compares the output line by line. A snippet that needs a name from another one, a path
relative to the repository or a figure that the code no longer gives fails
here."""

import os
import pathlib
import re
import subprocess
import sys

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
README = REPO / "README.md"
SYSTEMS = pathlib.Path(os.environ.get("SINGLETRACK_SYSTEMS", REPO / "target" / "system"))
BLOCK = re.compile(r"```python\n(.*?)```\s*\n(?:[^`\n]*\n)*?\s*```text\n(.*?)```", re.S)


def snippets() -> list[tuple[str, str]]:
    text = README.read_text()
    pairs = BLOCK.findall(text)
    assert len(pairs) == text.count("```python"), "every Python block is followed by its output"
    return pairs


#: FMI 3.0 with fmpy; fmpy Co-Simulation, the driver in the loop, Model
#: Exchange, libcosim (FMI 2.0); the systems in libcosim and in fmpy's SSP runner;
#: a batch study's results read with pyarrow.
SNIPPETS = 8


def test_the_readme_has_its_snippets():
    assert len(snippets()) == SNIPPETS


@pytest.mark.parametrize("index", range(SNIPPETS))
def test_a_readme_snippet_runs_alone_from_another_folder_and_prints_what_the_readme_shows(
        fmi2_archive, fmi3_archive, tmp_path, index):
    code, shown = snippets()[index]
    script = tmp_path / "snippet.py"
    script.write_text(code)
    run = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                         text=True, timeout=300,
                         env={**os.environ, "SINGLETRACK_FMU": fmi2_archive.path,
                              "SINGLETRACK_FMU3": fmi3_archive.path,
                              "SINGLETRACK_SYSTEMS": str(SYSTEMS.resolve()),
                              "SINGLETRACK_EXAMPLES": str(REPO / "examples")})
    assert run.returncode == 0, f"snippet {index + 1} failed:\n{run.stderr}"
    assert run.stdout.rstrip("\n").splitlines() == shown.rstrip("\n").splitlines()
