"""models.toml is the one list of models: every other list is derived from it or agrees
with it. A model's crates and its entry are all a new model needs; these tests fail while
anything in the tree disagrees (a crate not registered, an FMU built that is not, a
drop-in law without its checks, a list left in the Makefile, a page naming an unknown
model)."""

import re
import subprocess

import pytest

from conftest import DROP_IN, FMU_DIR, MODELS, ROOT

NAMES = [m["name"] for m in MODELS]


def package(folder):
    """The crate's name, as its Cargo.toml says (a crate is named after its folder)."""
    text = (ROOT / folder / "Cargo.toml").read_text()
    return re.search(r'^name = "([^"]+)"', text, re.M).group(1)


def crates_under(folder):
    return sorted(p.parent.relative_to(ROOT).as_posix() for p in (ROOT / folder).glob("*/Cargo.toml"))


def test_the_packager_reads_the_same_registry():
    done = subprocess.run([ROOT / "target" / "release" / "quadfmu-package", "models"], capture_output=True,
                          text=True, check=True)
    assert done.stdout.splitlines() == [f"{m['name']} {m['kind']} {package(m['export'])}" for m in MODELS]
    done = subprocess.run([ROOT / "target" / "release" / "quadfmu-package", "models", "--cargo"],
                          capture_output=True, text=True, check=True)
    assert done.stdout.split() == [w for m in MODELS for w in ("-p", package(m["export"]))]


@pytest.mark.parametrize("folder", [FMU_DIR, FMU_DIR.parent / "fmu3"], ids=["fmi2", "fmi3"])
def test_the_fmus_built_are_the_registered_models(folder):
    assert sorted(p.stem for p in folder.glob("*.fmu")) == sorted(NAMES)


def test_the_variable_pages_are_the_registered_models():
    assert sorted(p.stem for p in (ROOT / "docs" / "variables").glob("*.md")) == sorted(NAMES)


def test_every_export_crate_is_a_registered_model():
    assert crates_under("exports") == sorted(m["export"] for m in MODELS)


@pytest.mark.parametrize("domain, kind", [("controller", "controller"), ("environment", "environment")])
def test_every_model_crate_of_a_domain_is_registered(domain, kind):
    # controller/shared is the laws' common code, not a model.
    crates = [c for c in crates_under(domain) if c != "controller/shared"]
    assert crates == sorted(m["crate"] for m in MODELS if m["kind"] == kind)


@pytest.mark.parametrize("name", DROP_IN)
def test_every_drop_in_law_runs_the_checks_every_law_passes(name):
    crate = ROOT / next(m["crate"] for m in MODELS if m["name"] == name)
    tests = "".join(p.read_text() for p in (crate / "tests").glob("*.rs"))
    assert "conformance::drop_in_tests!(" in tests, f"{crate}/tests runs no conformance::drop_in_tests!"
    manifest = (crate / "Cargo.toml").read_text()
    assert re.search(r"^conformance(\.workspace| =)", manifest.split("[dev-dependencies]")[-1], re.M)


def test_no_list_of_models_is_kept_beside_the_registry():
    """The build's lists come from the registry: no model's crate or library is named in the
    Makefile or the build scripts, and the workspace takes the model crates by folder."""
    build = [line for path in [ROOT / "Makefile", *sorted((ROOT / "tools").glob("*.sh"))]
             for line in path.read_text().splitlines()]
    for line in build:
        named = {m["name"] for m in MODELS
                 for word in (package(m["export"]), package(m["export"]).replace("-", "_"), m["crate"] + "/")
                 if re.search(rf"(?<![\w/-]){re.escape(word)}", line)}
        assert len(named) <= 1, f"a list of models in the build: {line.strip()!r}: take it from the registry"
    members = (ROOT / "Cargo.toml").read_text().split("members = [")[1].split("]")[0]
    for m in MODELS:
        if "/" in m["crate"]:
            assert f'"{m["crate"]}"' not in members, f"{m['crate']} is listed in the workspace members"
    assert '"controller/*"' in members and '"environment/*"' in members and '"exports/*"' in members


def test_the_readme_names_no_model_that_is_not_registered():
    readme = (ROOT / "README.md").read_text()
    table = readme[readme.index("## What there is"):]
    table = table[:table.index("\n## ")]
    # Placeholders (`NAME.fmu`) are capitals only.
    named = set(re.findall(r"`(?:target/fmu3?/)?([A-Z][a-z][A-Za-z0-9]*)\.fmu`", table))
    assert named, "no FMU named in README's table"
    assert named <= set(NAMES), named - set(NAMES)
    for m in MODELS:
        if m["kind"] != "controller":
            assert f"`target/fmu/{m['name']}.fmu`" in table, f"README's table lacks {m['name']}"
        assert (ROOT / m["docs"]).is_file(), m["docs"]
    layout = readme[readme.index("## Layout"):]
    row = next(line for line in layout.splitlines() if line.startswith("| `controller/` |"))
    for folder in re.findall(r"`([a-z0-9-]+)/`", row.split("|")[2]):
        assert folder == "shared" or f"controller/{folder}" in [m["crate"] for m in MODELS], folder
