"""pyproject.toml as setuptools reads it without a deprecation warning (issue 9, item 24)."""
from __future__ import annotations

import os
import re
import tomllib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_the_license_is_an_spdx_expression_and_the_build_reads_one():
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as fh:
        project = tomllib.load(fh)
    # expect: a string, not the table setuptools stops reading in February 2027
    assert project["project"]["license"] == "MIT"
    # and a setuptools that reads it (77.0 is the first)
    requires = project["build-system"]["requires"]
    version = next(re.fullmatch(r"setuptools>=([0-9]+)", r).group(1) for r in requires if r.startswith("setuptools"))
    assert int(version) >= 77
