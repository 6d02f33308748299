"""The README's code runs as written and prints what the README says it prints."""

import math
import re
import subprocess
import sys

import pytest

from master_helpers import ROOT


def snippet(section):
    """The first ```python block after the README heading `section`."""
    text = (ROOT / "README.md").read_text()
    after = text[text.index(f"## {section}\n"):]
    return re.search(r"```python\n(.*?)```", after, re.S).group(1)


def test_the_fmpy_snippet_prints_its_results_and_nothing_else():
    """fmpy printed `Warning: missing input for variable "wind_x"` (y, z) for a snippet
    that feeds inputs as a table without the wind; the snippet gives them as start values
    and prints its two results, nothing more."""
    done = subprocess.run([sys.executable, "-c", snippet("Using the FMUs elsewhere")],
                          capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert "missing input" not in done.stdout + done.stderr and done.stderr == "", done.stderr
    hover, circle = done.stdout.splitlines()
    assert hover == "hover: z = 1.0000 m at 10 s", hover
    x, y = map(float, re.fullmatch(r"circle: \(x, y\) = \((\S+), (\S+)\) m at 10 s", circle).groups())
    readme = (ROOT / "README.md").read_text()
    assert f"`{hover}`" in readme and f"`{circle}`" in readme
    assert (x, y) == pytest.approx((math.cos(10), math.sin(10)), abs=0.05)
