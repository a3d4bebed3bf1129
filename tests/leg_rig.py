"""The crawler-leg test rig (tests/data/leg_rig.toml), read through derive.modelfile.

The ``leg`` family is not built (derive/modelfile.py ``BUILT_FAMILIES``), so :func:`load_model`
refuses the file at its last check, ``_check_family``; every component (actuators, joint mounts,
DH table, master) is validated as usual. :func:`load_leg_rig` reads it with that one check
switched off; tests/test_mechanism.py::test_the_leg_rig_is_refused_only_for_its_family proves
that it is the only check skipped.
"""
from __future__ import annotations

import functools
from pathlib import Path
from unittest import mock

from derive import modelfile

RIG_PATH = Path(__file__).resolve().parent / "data" / "leg_rig.toml"


@functools.lru_cache(maxsize=None)
def load_leg_rig(path: Path = RIG_PATH) -> modelfile.Model:
    with mock.patch.object(modelfile, "_check_family", lambda data, where: None):
        return modelfile.load_model(path, note=None)
