"""pneupass runtime: compiles and loads the generated C and calls it (no physics lives here)."""
from .library import CompiledModel, load

__all__ = ["CompiledModel", "load"]
