"""The documentation site builds from the sources with warnings as errors, and the README's links resolve."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_the_site_builds_without_a_warning(tmp_path):
    pytest.importorskip("sphinx")
    pytest.importorskip("myst_parser")
    out = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
                          str(ROOT / "docs" / "site"), str(tmp_path)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    api = (tmp_path / "api.html").read_text()
    assert "safety_filter" in api and "from_axes" in api and "audit_bag" in api


def test_every_relative_link_of_the_readme_and_the_pages_exists():
    for page in [ROOT / "README.md", *sorted((ROOT / "docs" / "site").glob("*.md"))]:
        for target in re.findall(r"\]\(([^)#:]+)\)", page.read_text()):
            assert (page.parent / target).exists(), (page.name, target)
