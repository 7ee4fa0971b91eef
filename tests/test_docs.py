"""The README is a newcomer's page; every link of it and of docs/ stays inside the repository."""

import re

import numpy as np
import yaml

from otmorph.cli import main
from otmorph.io.ply import write_ply
from tests.conftest import ROOT

PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")


def test_every_link_is_inside_the_repository_and_exists():
    for page in PAGES:
        for target in LINK.findall(page.read_text(encoding="utf-8")):
            if target.startswith(("http://", "https://")):
                continue
            resolved = (page.parent / target).resolve()
            assert resolved.is_relative_to(ROOT), (page.name, target)
            assert resolved.exists(), (page.name, target)


def test_the_readme_is_short_and_links_every_docs_page():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(readme.splitlines()) < 150
    for page in PAGES[1:]:
        assert f"(docs/{page.name})" in readme, page.name
    for command in ("make run", "make test", "otmorph check-config", "--configfile my.yaml"):
        assert command in readme


def test_the_readmes_config_is_valid_and_checks_clean(tmp_path, rng, monkeypatch):
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    block = readme.split("A minimal config")[1].split("```yaml\n")[1].split("```")[0]
    config = yaml.safe_load(block)
    (tmp_path / "scans").mkdir()
    for scan in config["plants"]["tomato"]["scans"]:
        points = rng.normal(size=(200, 3)) * 30.0  # millimetres, as the example says
        if scan["path"].endswith(".ply"):
            write_ply(tmp_path / scan["path"], {a: points[:, i] for i, a in enumerate("xyz")})
        else:  # a text table with an intensity column, as its columns: line says
            np.savetxt(tmp_path / scan["path"], np.column_stack([points, rng.random(200)]))
    (tmp_path / "my.yaml").write_text(block)
    monkeypatch.chdir(tmp_path)
    assert main(["check-config", "my.yaml"]) == 0
