"""The README's promises hold: its Quick start has exactly two commands, the bundled problem it
names exists, and its Python API example runs."""

import re
from pathlib import Path

README = Path("README.md").read_text()


def _quick_start_commands():
    block = re.search(r"^##\s*Quick start\s*$(.*?)^```[^\n]*\n(.*?)^```", README, re.S | re.M)
    assert block, "README needs a '## Quick start' section with a code block"
    return [
        line for line in block.group(2).splitlines() if line.strip() and not line.startswith("#")
    ]


def test_quick_start_has_an_install_and_main_job_and_a_test_command():
    first, second = _quick_start_commands()
    assert first.startswith("pip install") and "limbtwin design" in first
    problem = re.search(r"limbtwin design (\S+)", first).group(1)
    assert Path(problem).is_file()
    assert second.strip() == "pytest"


def test_python_api_example_runs():
    code = re.search(r"^## Python API\s*$.*?^```python\n(.*?)^```", README, re.S | re.M).group(1)
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)  # noqa: S102 - our own documentation
    assert namespace["run"].best is not None
    assert namespace["front"].points
    assert len(namespace["members"]) == 100
