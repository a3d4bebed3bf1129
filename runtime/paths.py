"""Where things are: the checkout's generated/ and models/, and the build cache."""
from __future__ import annotations

import os
from pathlib import Path

PROJECT_ROOT = Path(__file__).resolve().parent.parent
GENERATED_DIR = PROJECT_ROOT / "generated"
MODELS_DIR = PROJECT_ROOT / "models"
SCENARIOS_DIR = PROJECT_ROOT / "scenarios"


def cache_dir() -> Path:
    """Compiled libraries; ``PNEUPASS_CACHE`` overrides ``build/cache`` in the checkout."""
    path = Path(os.environ.get("PNEUPASS_CACHE", PROJECT_ROOT / "build" / "cache"))
    path.mkdir(parents=True, exist_ok=True)
    return path
