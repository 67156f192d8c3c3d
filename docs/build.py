"""Build the API documentation site from the docstrings (pdoc) and check its links.

    python docs/build.py [--out docs/site]

One page per module of :data:`MODULES`: every environment (its observation, action and reward
tables are the env classes' docstrings), the PettingZoo and vector envs, the controllers, the
rollout evaluation, the CLI, the planner and predictor APIs, the data formats. The link check
fails the build when a page links to a page or an anchor that was not written.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

MODULES = (
    "hrc_envs",
    "hrc_envs.envs",
    "hrc_envs.envs.base",
    "hrc_envs.envs.handover",
    "hrc_envs.envs.avoidance",
    "hrc_envs.envs.pick_handover",
    "hrc_envs.envs.parallel",
    "hrc_envs.envs.vector",
    "hrc_envs.envs.participant",
    "hrc_envs.envs.episode_lists",
    "hrc_envs.envs.tasks",
    "hrc_envs.envs.tasks.base",
    "hrc_envs.envs.tasks.handover",
    "hrc_envs.envs.tasks.avoidance",
    "hrc_envs.envs.tasks.pick_handover",
    "hrc_envs.episodes",
    "hrc_envs.controllers",
    "hrc_envs.controllers.base",
    "hrc_envs.controllers.trajopt",
    "hrc_envs.controllers.sb3",
    "hrc_envs.controllers.oracle",
    "hrc_envs.controllers.scripted",
    "hrc_envs.eval.rollout",
    "hrc_envs.eval.metrics",
    "hrc_envs.cli",
    "hrc_envs.plan",
    "hrc_envs.predict",
    "hrc_envs.data",
    "hrc_envs.data.mogaze",
    "hrc_envs.kinematics",
    "hrc_envs.scene",
    "hrc_envs.conventions",
    "hrc_envs.errors",
)
"""The documented modules (the public API)."""

_HREF = re.compile(r'href="([^"#]*)(?:#([^"]*))?"')
_ID = re.compile(r'id="([^"]+)"')


def build(out: Path) -> list[Path]:
    """Write the site to ``out``; the HTML pages written."""
    import pdoc
    import pdoc.render

    pdoc.render.configure(docformat="restructuredtext", search=True)
    pdoc.pdoc(*MODULES, output_directory=out)
    return sorted(out.rglob("*.html"))


def broken_links(pages: list[Path]) -> list[str]:
    """Relative links (and their anchors) that point nowhere, as ``page: target``."""
    ids = {page.resolve(): set(_ID.findall(page.read_text())) for page in pages}
    broken = []
    for page in pages:
        for target, anchor in _HREF.findall(page.read_text()):
            if re.match(r"^[a-z]+:", target) or "${" in target:  # http:, ...; search's template
                continue
            path = (page.parent / target).resolve() if target else page.resolve()
            if path not in ids:
                if not path.is_file():  # search.js and the like are files, not pages
                    broken.append(f"{page.name}: {target}")
            elif anchor and anchor not in ids[path]:
                broken.append(f"{page.name}: {target}#{anchor}")
    return broken


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "site")
    args = p.parse_args(argv)
    pages = build(args.out)
    broken = broken_links(pages)
    print(f"wrote {len(pages)} pages to {args.out}; {len(broken)} broken links")
    for link in broken[:50]:
        print("  broken:", link)
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())
