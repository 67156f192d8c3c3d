"""Where the shipped MJCF files are.

In a built wheel the repository's ``assets/mjcf`` folder is packaged as ``hrc_envs/assets/mjcf``; in a
source checkout (editable install) it is read from the repository root. Nothing depends on the working
directory.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["HUMAN_XML", "KITCHEN_XML", "PEPPER_XML", "mjcf_dir"]


def mjcf_dir() -> Path:
    """The folder holding ``kitchen/``, ``pepper/`` and ``human/`` MJCF models."""
    here = Path(__file__).resolve().parent
    for candidate in (here / "mjcf", here.parents[1] / "assets" / "mjcf"):
        if (candidate / "pepper" / "pepper.xml").is_file():
            return candidate
    raise FileNotFoundError(
        f"hrc_envs MJCF assets not found in {here / 'mjcf'} (installed wheel) or "
        f"{here.parents[1] / 'assets' / 'mjcf'} (source checkout); reinstall the package"
    )


KITCHEN_XML = "kitchen/kitchen.xml"
PEPPER_XML = "pepper/pepper.xml"
HUMAN_XML = "human/human.xml"
