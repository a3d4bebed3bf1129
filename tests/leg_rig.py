"""The crawler-leg test rig (tests/data/leg_rig.toml), read through derive.modelfile.

The same rig as models/leg_iso.toml (the ``leg`` family), kept as the fixture of the mechanism and
truth-plant tests so that editing a shipped model file does not move their proofs.
"""
from __future__ import annotations

import functools
from pathlib import Path

from derive import modelfile

RIG_PATH = Path(__file__).resolve().parent / "data" / "leg_rig.toml"


@functools.lru_cache(maxsize=None)
def load_leg_rig(path: Path = RIG_PATH) -> modelfile.Model:
    return modelfile.load_model(path, note=None)
