"""High-precision evaluation of the sympy reference of a FunctionSpec (mpmath, 40 digits)."""
from __future__ import annotations

import mpmath
import numpy as np
import sympy as sp
from sympy.codegen.cfunctions import expm1, log1p

mpmath.mp.dps = 40
_MODULES = [{"expm1": mpmath.expm1, "log1p": mpmath.log1p, "Max": max, "Min": min}, "mpmath"]


class Reference:
    """``ref(**inputs) -> {output: float or ndarray}`` from a spec's sympy expressions."""

    def __init__(self, spec):
        if spec.sympy_outputs is None:
            raise ValueError(f"{spec.name} is built in CasADi and has no sympy reference")
        self.spec = spec
        args = []
        for p in spec.inputs:
            sym = spec.symbols[p.name]
            args.extend(list(sym) if isinstance(sym, sp.MatrixBase) else [sym])
        self.funcs = {}
        for p in spec.outputs:
            e = spec.sympy_outputs[p.name]
            elems = list(e) if isinstance(e, sp.MatrixBase) else [e]
            self.funcs[p.name] = [sp.lambdify(args, x, modules=_MODULES) for x in elems]

    def __call__(self, **values):
        flat = []
        for p in self.spec.inputs:
            v = np.atleast_1d(np.asarray(values[p.name], dtype=float))
            flat.extend(mpmath.mpf(float(x)) for x in v)
        out = {}
        for name, fs in self.funcs.items():
            vals = [float(f(*flat)) for f in fs]
            out[name] = vals[0] if len(vals) == 1 else np.array(vals)
        return out


__all__ = ["Reference", "expm1", "log1p"]
