"""The docs run as written and print what they say they print (as doctests do).

Every fenced `sh` and `python` block of README.md and docs/*.md runs, from the checkout's
root, with `target/release` on PATH; what the docs state as its output is checked. The
convention is docs/testing.md's (#the-docs-test), in short:

- A ```python block runs as a script; it must exit 0.
- A ```sh block runs line by line (a line ending in `\\` goes on); each command must
  exit 0, or the number its trailing comment begins with (`# exit 2: …`).
- A line whose comment says `not run by the docs test: REASON`, or a block after
  `<!-- doc-test: skip: REASON -->`, is not run, and the test says why.
- `make …` lines are not run: `make test` has built the tree before it runs this test.
- A command whose program is not installed (OMSimulator, fmusim, …) is skipped, saying so.
- `quadfmu view …` and `quadfmu run --view …` serve until stopped: they are started, must
  print their URL, and are stopped.
- A fenced block (or a markdown table) after `<!-- doc-test: prints -->` states lines of
  the output (stdout and stderr) of the block run before it, in order;
  `<!-- doc-test: prints exactly -->` states all of it. In them `…` stands for any text
  (timings are left out so), runs of spaces for any spaces, and each number holds to the
  precision it is written with (`0.0295` means 0.02945 ≤ x ≤ 0.02955).
- A block after `<!-- doc-test: file PATH -->` is the text of that file in the tree (less
  the comment lines it starts with).
"""

import dataclasses
import os
import re
import shutil
import subprocess
import sys

import pytest

from master_helpers import ROOT

DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
MARKER = re.compile(r"<!--\s*doc-test:\s*(.*?)\s*-->", re.S)
FENCE = re.compile(r"^( *)```(\w*)[^\n]*\n(.*?)^\1```[ \t]*$", re.S | re.M)
SKIP = "not run by the docs test:"
NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
# A number stands alone: not part of a name (`plant_9`, `x0`, `omega[1]` keep theirs).
NUMBER_IN_TEXT = re.compile(rf"(?<![\w.]){NUMBER}(?![\w.])")


@dataclasses.dataclass
class Block:
    path: object
    line: int
    lang: str
    text: str
    marker: str | None  # the doc-test comment just before it
    prints: object = None  # the output block that follows, if any
    exact: bool = False

    @property
    def id(self):
        return f"{self.path.relative_to(ROOT)}:{self.line}"


def blocks(path):
    """The fenced blocks of a markdown file, each with the doc-test marker before it."""
    text = path.read_text()
    found = []
    for m in FENCE.finditer(text):
        before = text[:m.start()].rstrip()
        markers = MARKER.findall(before[-300:]) if before.endswith("-->") else []
        body = "\n".join(line[len(m.group(1)):] for line in m.group(3).splitlines())
        found.append(Block(path, text.count("\n", 0, m.start()) + 1, m.group(2), body,
                           markers[-1] if markers else None))
    # A stated output may be a markdown table right after its marker, rendered as a table.
    for m in re.finditer(r"<!--\s*doc-test:\s*(prints(?: exactly)?)\s*-->[ \t]*\n((?:\|[^\n]*\n)+)", text):
        found.append(Block(path, text.count("\n", 0, m.start(2)) + 1, "table", m.group(2), m.group(1)))
    found.sort(key=lambda b: b.line)
    runnable = []
    for i, b in enumerate(found):
        if b.marker in ("prints", "prints exactly"):
            ran = [r for r in found[:i] if r.lang in ("sh", "python")]
            assert ran, f"{b.id}: an output block with no sh or python block before it"
            ran[-1].prints, ran[-1].exact = b.text, b.marker == "prints exactly"
        if b.lang in ("sh", "python"):
            runnable.append(b)
    return found, runnable


ALL = [(b, r) for path in DOCS for b, r in [blocks(path)]]
RUNNABLE = [b for _, runs in ALL for b in runs]
FILES = [b for found, _ in ALL for b in found if b.marker and b.marker.startswith("file ")]


def commands(text):
    """The commands of an sh block: (line, command, comment), continuations joined."""
    out, pending, start = [], "", 0
    for k, line in enumerate(text.splitlines()):
        if not pending:
            start = k
        if line.rstrip().endswith("\\"):
            pending += line.rstrip()[:-1] + " "
            continue
        whole, pending = pending + line, ""
        if not whole.strip() or whole.lstrip().startswith("#"):
            continue
        command, comment = split_comment(whole)
        out.append((start, command.strip(), comment))
    return out


def split_comment(line):
    """A shell line and its trailing comment (a `#` after a space, outside quotes)."""
    quote = None
    for i, c in enumerate(line):
        if quote:
            quote = None if c == quote else quote
        elif c in "'\"":
            quote = c
        elif c == "#" and (i == 0 or line[i - 1].isspace()):
            return line[:i], line[i + 1:].strip()
    return line, ""


def environment():
    env = dict(os.environ)
    env["PATH"] = f"{ROOT / 'target' / 'release'}{os.pathsep}{env['PATH']}"
    # `python` in a command is the test venv's, as in a shell with it activated.
    env["PATH"] = f"{os.path.dirname(sys.executable)}{os.pathsep}{env['PATH']}"
    env.pop("QUADFMU_SSP", None)
    return env


def serves(command):
    return re.search(r"\bquadfmu (view\b|run\b.*--view\b)", command) is not None


def run_server(command, env):
    """Start a command that serves until stopped, read until it prints its URL, stop it."""
    process = subprocess.Popen(["bash", "-c", f"exec {command}"], cwd=ROOT, env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines = []
    try:
        for line in process.stdout:
            lines.append(line)
            if "http://127.0.0.1:" in line:
                break
    finally:
        process.kill()
        rest, _ = process.communicate()
        lines.append(rest or "")
    text = "".join(lines)
    assert "http://127.0.0.1:" in text, f"`{command}` printed no URL:\n{text}"
    return text


def run_block(block):
    """Run a block; its stdout and stderr, and what was skipped (with the reasons)."""
    env = environment()
    if block.lang == "python":
        if SKIP in block.text:
            return None, [f"{block.id}: {block.text.split(SKIP, 1)[1].splitlines()[0].strip()}"]
        done = subprocess.run([sys.executable, "-c", block.text], cwd=ROOT, env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True, timeout=600)
        assert done.returncode == 0, f"{block.id}: exit {done.returncode}\n{done.stdout}"
        return done.stdout, []
    output, skipped, ran = [], [], 0
    for k, command, comment in commands(block.text):
        where = f"{block.id}+{k}: `{command}`"
        if SKIP in comment:
            skipped.append(f"{where}: {comment.split(SKIP, 1)[1].strip()}")
            continue
        if command.startswith("make "):
            skipped.append(f"{where}: a make target, not run here (make test builds the tree before this test)")
            continue
        program = command.split()[0]
        if "/" not in program and shutil.which(program, path=env["PATH"]) is None:
            skipped.append(f"{where}: {program} is not installed")
            continue
        if serves(command):
            output.append(run_server(command, env))
            continue
        expected = int(m.group(1)) if (m := re.match(r"exit (\d+)\b", comment)) else 0
        done = subprocess.run(["bash", "-c", command], cwd=ROOT, env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True, timeout=600)
        assert done.returncode == expected, \
            f"{where} exited {done.returncode}, the docs say {expected}\n{done.stdout}"
        output.append(done.stdout)
    return "".join(output), skipped


def pattern(line):
    """A stated output line as a regex, its numbers as groups, and their stated texts."""
    parts, numbers, at = [], [], 0
    for m in NUMBER_IN_TEXT.finditer(line):
        parts.append(literal(line[at:m.start()]))
        parts.append(f"({NUMBER}|NaN|inf|-inf)")
        numbers.append(m.group())
        at = m.end()
    parts.append(literal(line[at:]))
    return re.compile("".join(parts)), numbers


def literal(text):
    """Stated text as a regex: `…` any text, a run of spaces any spaces."""
    return ".*?".join("".join(r"\s+" if t.isspace() else re.escape(t) for t in re.split(r"(\s+)", piece))
                      for piece in re.split(r"\s*…\s*", text))


def close(actual, stated):
    """`actual` rounds to `stated` at the precision `stated` is written with."""
    mantissa = re.split(r"[eE]", stated)[0]
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    exponent = int(re.split(r"[eE]", stated)[1]) if re.search(r"[eE]", stated) else 0
    half = 0.5 * 10.0 ** (exponent - decimals)
    try:
        a = float(actual)
    except ValueError:
        return False
    return abs(a - float(stated)) <= half * (1 + 1e-9)


def matches(stated, actual_line):
    regex, numbers = pattern(stated.strip())
    m = regex.fullmatch(actual_line.strip())
    return m is not None and all(close(a, s) for a, s in zip(m.groups(), numbers))


def check_output(block, output):
    stated = [line for line in block.prints.splitlines() if line.strip()]
    actual = [line for line in output.splitlines() if line.strip()]
    if block.exact:
        assert len(stated) == len(actual) and all(matches(s, a) for s, a in zip(stated, actual)), \
            f"{block.id} prints:\n{output}\nthe docs say exactly:\n{block.prints}"
        return
    at = 0
    for s in stated:
        while at < len(actual) and not matches(s, actual[at]):
            at += 1
        assert at < len(actual), f"{block.id}: the docs say it prints\n  {s}\nbut it printed:\n{output}"
        at += 1


@pytest.mark.parametrize("block", RUNNABLE, ids=lambda b: b.id)
def test_every_command_and_snippet_runs_and_prints_what_the_docs_say(block):
    if block.marker and block.marker.startswith("skip"):
        pytest.skip(f"{block.id}: {block.marker.split(':', 1)[1].strip()}")
    output, skipped = run_block(block)
    if skipped and not output:
        pytest.skip("; ".join(skipped))  # what it would print is not checked either
    if block.prints is not None:
        assert output is not None, f"{block.id}: states an output but is not run"
        check_output(block, output)


@pytest.mark.parametrize("block", FILES, ids=lambda b: b.id)
def test_a_file_shown_in_the_docs_is_the_file_in_the_tree(block):
    """The file may start with comment lines the docs leave out."""
    path = ROOT / block.marker.split(" ", 1)[1]
    lines = path.read_text().splitlines()
    while lines and lines[0].startswith("#"):
        lines.pop(0)
    assert block.text.strip() == "\n".join(lines).strip(), f"{block.id} differs from {path}"


def test_the_number_matching_holds_to_the_stated_precision():
    assert matches("| RMS x | 0.0295 |", "| RMS x |   0.02954 |")
    assert not matches("| RMS x | 0.0295 |", "| RMS x | 0.0296 |")
    assert matches("vehicle 9 at 2.460 s in plant_9", "vehicle 9 at 2.4604 s in plant_9")
    assert not matches("plant_9", "plant_8")
    assert matches("10000 steps of 0.001 s, … wall time (…x real time)",
                   "10000 steps of 0.001 s, jacobi-feedthrough algorithm, 0.011 s wall time (900x real time)")
    assert matches("1e-9", "1.04e-9") and not matches("1e-9", "2e-9")
    assert matches("| 2.460 | 3.898 | plant_9 | -0.413 |", "| 2.460 | 3.898 | plant_9 | -0.413 |")
    assert commands("a # c\nb \\\n  --x 1  # exit 2: no\n") == [(0, "a", "c"), (1, "b    --x 1", "exit 2: no")]


def test_every_doc_has_its_blocks_found():
    """A fence the parser misses (an indented one, a typo) would silently not run."""
    for path in DOCS:
        fences = sum(1 for line in path.read_text().splitlines() if line.strip().startswith("```"))
        found = [b for b in blocks(path)[0] if b.lang != "table"]
        assert fences == 2 * len(found), f"{path.name}: {fences} fence lines, {len(found)} blocks read"


def test_the_readme_layout_table_is_the_tree():
    """Every top-level folder the repository holds has a row, and every row's folder exists."""
    readme = (ROOT / "README.md").read_text()
    layout = readme[readme.index("## Layout"):]
    layout = layout[:layout.index("\n## ")]
    rows = re.findall(r"^\| `([^`]+)/` \|", layout, re.M)
    tracked = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    folders = {line.split("/")[0] for line in tracked.splitlines() if "/" in line}
    assert folders == {r.split("/")[0] for r in rows}, "README's layout table and the tree's folders differ"
    for row in rows:
        assert list(ROOT.glob(re.sub(r"<[^>]+>", "*", row))), f"README's layout names {row}/, which is not there"


def test_the_readme_names_every_package_the_system_deps_install():
    script = (ROOT / "tools" / "system-deps.sh").read_text()
    packages = set(re.findall(r"(?:missing|optional)\+=\(([\w.+-]+)\)", script))
    readme = (ROOT / "README.md").read_text()
    mingw = {p for p in packages if "mingw" in p}
    assert packages - mingw and all(f"`{p}`" in readme for p in packages - mingw), \
        [p for p in packages - mingw if f"`{p}`" not in readme]
    assert mingw and "mingw-w64" in readme


def test_every_relative_link_in_the_docs_leads_somewhere():
    for path in DOCS:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", path.read_text()):
            if re.match(r"\w+:", target):
                continue
            assert (path.parent / target).exists(), f"{path.relative_to(ROOT)} links to {target}, which is not there"
