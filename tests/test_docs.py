"""The documentation site builds from the docstrings with every link resolving."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_site_builds_with_a_page_per_env_and_no_broken_link(tmp_path):
    sys.path.insert(0, str(ROOT / "docs"))
    try:
        import build
    finally:
        sys.path.pop(0)
    pages = build.build(tmp_path)
    assert build.broken_links(pages) == []
    names = {p.relative_to(tmp_path).as_posix() for p in pages}
    for module in build.MODULES:
        assert module.replace(".", "/") + ".html" in names, module
    for env in ("handover", "avoidance", "pick_handover"):
        text = (tmp_path / "hrc_envs" / "envs" / f"{env}.html").read_text()
        for section in ("Action Space", "Observation Space", "Rewards"):
            assert section in text, (env, section)
