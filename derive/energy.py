"""Storage functions and port efforts of the actuator's air [THEORY §4-5; seed Eqs. 3.29-3.96].

Every storage function here is the work a chamber does on its way to a reference state along its
process curve ``P V^n = const`` (``n = 1`` isothermal, ``n = gamma`` adiabatic), written in the
volume ratio ``1 + z = V_ref / V``. One shape function carries all of them [R]::

    h_n(z) = integral_0^z ((1+s)^-n - (1+z)^-n) ds = n integral_0^z s (1+s)^(-n-1) ds  >= 0
    h_1(z) = ln(1+z) - z/(1+z)
    h_n(z) = (1 - (1+z)^(1-n))/(n-1) - z (1+z)^-n                      (n != 1)

- one chamber against ambient [S 3.39; isothermal R]: ``W_act = m W_m(P, Po) = P V h_n(pi^(1/n) - 1)``,
  ``pi = P/Po``; port effort [S 3.58, 3.67, 3.71-3.72] ``Phi = R To ln pi`` or ``Cp To (pi^((gamma-1)/gamma) - 1)``;
- two chambers [S 3.93-3.94; R]: ``W = a y1 h_n(z1) + b y2 h_n(z2)`` with the offset ``delta`` of
  :mod:`derive.equilibrium` (``G = Po Ap``: ``W_act``; ``G = Po Ap + Fad``: ``W_e`` of §5);
  chamber efforts ``Phi(P, P_ref) = R To ln(1+z)`` or ``Cp T (1 - (1+z)^(1-gamma))``;
- exergy [§4.3, R]: ``X = m To (Cv phi(T/To) + R phi(T Po/(To P)))``, ``phi(t) = t - 1 - ln t >= 0``,
  which is §4.3's ``m [Cv (T-To) + Po (R T/P - R To/Po) - To (Cp ln(T/To) - R ln(P/Po))]`` regrouped.

These are THEORY's printed forms rearranged so that no subtraction cancels: ``h_n`` and ``phi``
vanish to second order at the reference, so near it they are evaluated by their Taylor
polynomial (``|z| < SERIES_RADIUS``), elsewhere through ``log1p``/``expm1``. The equality of
every form with THEORY's, the rate laws and the quadratures are proved in verify/obligations.py
(run by tests/test_energy*.py and ``pneupass check``); docs/theory.md lists them.
"""
from __future__ import annotations

from collections.abc import Mapping

import casadi as ca
import sympy as sp
from sympy.codegen.cfunctions import expm1, log1p

from .actuator import Cylinder
from .chamber import polytropic_index, temperature
from .equilibrium import equilibrium_offset, isothermal_offset
from .gas import Gas, exact
from .translate import Translator
from .valve import mass_flux

# |z| below this: Taylor polynomial. Outside, the closed form's cancellation costs a relative
# error of about 2 eps/|z| (4e-14 at the switch); inside, SERIES_TERMS terms leave a truncation
# below 1e-17 relative (tests/test_energy_math.py::test_series_meet_closed_forms_at_the_switch).
SERIES_RADIUS = sp.Rational(1, 100)
SERIES_TERMS = 10
# The closed forms see z clamped here: finite (also their gradients) where the branch is not
# taken. A physical z is > -1 (a chamber keeps a positive volume), far above.
_Z_FLOOR = sp.Rational(-1) + sp.Rational(1, 10**12)


def _horner(coefficients, z):
    out = coefficients[-1]
    for c in reversed(coefficients[:-1]):
        out = c + z * out
    return out


def _work_series_coefficients_poly(z, n, terms: int = SERIES_TERMS):
    """``sum_k c_k z^k`` with ``c_k = n binom(-n-1, k)/(k+2)`` (Horner form)."""
    coefficients = [sp.expand_func(n * (-1) ** k * sp.rf(n + 1, k) / sp.factorial(k) / (k + 2))
                    for k in range(terms)]
    return _horner(coefficients, z)


def work_shape_series(z, n, terms: int = SERIES_TERMS):
    """Taylor polynomial of ``h_n``: ``n sum_k binom(-n-1, k) z^(k+2)/(k+2)``, ``k < terms``."""
    return z**2 * _work_series_coefficients_poly(z, n, terms)


def work_shape_closed(z, n):
    """``h_n(z)`` in closed form through ``log1p``/``expm1`` (exact for every ``z > -1``)."""
    if n == 1:
        return log1p(z) - z / (1 + z)
    return -expm1((1 - n) * log1p(z)) / (n - 1) - z * sp.exp(-n * log1p(z))


def _switched(series, closed, z):
    small = sp.Abs(z) < SERIES_RADIUS
    z_far = sp.Piecewise((SERIES_RADIUS, small), (sp.Max(z, _Z_FLOOR), True))
    return sp.Piecewise((series(z), small), (closed(z_far), True))


def work_shape(z, n):
    """``h_n(z) >= 0``, zero only at ``z = 0`` [R]: series for ``|z| < SERIES_RADIUS``, else closed form."""
    return _switched(lambda s: work_shape_series(s, n), lambda s: work_shape_closed(s, n), z)


def work_quotient(z, n):
    """``g_n(z) = h_n(z)/z`` (THEORY §6.2's ``W_e/delta`` shape), finite at ``z = 0`` [R]."""
    return _switched(lambda s: _work_series_coefficients_poly(s, n) * s,
                     lambda s: work_shape_closed(s, n) / s, z)


def log_excess_series(eps, terms: int = SERIES_TERMS):
    """Taylor polynomial of ``eps - ln(1 + eps) = sum_{k>=2} (-1)^k eps^k / k``."""
    coefficients = [sp.Rational((-1) ** k, k) for k in range(2, terms + 2)]
    return eps**2 * _horner(coefficients, eps)


def log_excess(eps):
    """``phi(1 + eps) = eps - ln(1 + eps) >= 0``, zero only at ``eps = 0`` [R]."""
    return _switched(log_excess_series, lambda s: s - log1p(s), eps)


# ---------------------------------------------------------------------------------------------
# one chamber against ambient  [§4.1, §4.3]

def relative_excess(value, reference):
    """``(value - reference)/reference`` as one subtraction, then one scaling: exactly 0 at the
    reference and accurate near it. (Sympy would distribute the scaling into
    ``value/reference - 1``, which rounds before it subtracts.)"""
    return sp.Mul(value - reference, 1 / reference, evaluate=False)

def chamber_work(P, V, process: str, gas: Gas):
    """``W_act = m W_m(P, Po) = P V h_n(pi^(1/n) - 1)``, ``pi = P/Po`` [S 3.39 adiabatic; R isothermal].

    ``pi^(1/n) = V_o/V``: the volume the same mass fills at ``Po`` on its process curve.
    """
    pi_excess = relative_excess(P, gas.Po)
    if process == "isothermal":
        z = pi_excess
    else:
        z = expm1(log1p(pi_excess) / polytropic_index(process, gas))
    return P * V * work_shape(z, polytropic_index(process, gas))


def chamber_effort(P, process: str, gas: Gas):
    """Fluid-port effort ``Phi = R To ln(P/Po)`` (isothermal) or ``Cp (T - To)`` (adiabatic) [S 3.58, 3.67, 3.71-3.72]."""
    log_pi = log1p(relative_excess(P, gas.Po))
    if process == "isothermal":
        return gas.R * gas.To * log_pi
    polytropic_index(process, gas)
    return gas.Cp * gas.To * expm1(log_pi * (gas.gamma - 1) / gas.gamma)


def chamber_exergy(P, T, V, gas: Gas):
    """``X = m To (Cv phi(T/To) + R phi(T Po/(To P)))``, ``m = P V/(R T)`` [§4.3; R].

    Equal to §4.3's ``m [Cv (T - To) + Po (R T/P - R To/Po) - To (Cp ln(T/To) - R ln(P/Po))]``;
    both terms are >= 0, so ``X >= 0`` with equality only at ``(Po, To)``.
    """
    theta_excess = relative_excess(T, gas.To)
    pi_excess = relative_excess(P, gas.Po)
    ratio_excess = (theta_excess - pi_excess) / (1 + pi_excess)  # T Po/(To P) - 1
    theta = T / gas.To
    return P * V / theta * (log_excess(theta_excess) / (gas.gamma - 1) + log_excess(ratio_excess))


def flow_exergy(P, T, gas: Gas):
    """``psi = Cp (T - To) - To (Cp ln(T/To) - R ln(P/Po)) = Cp To phi(T/To) + R To ln(P/Po)`` [§4.3; R]."""
    return (gas.Cp * gas.To * log_excess(relative_excess(T, gas.To))
            + gas.R * gas.To * log1p(relative_excess(P, gas.Po)))


# ---------------------------------------------------------------------------------------------
# two chambers  [§4.2, §5]

def offset_ratios(x, delta, cyl: Cylinder):
    """``(z1, z2) = (delta/y1, -delta/y2)``: volume ratios ``V_ref/V - 1`` of the two chambers."""
    return delta / (cyl.L1o + x), -delta / (cyl.L2o - x)


def two_chamber_work(x, P1, P2, delta, cyl: Cylinder, process: str, gas: Gas):
    """``m1 W_m(P1, P1r) + m2 W_m(P2, P2r) = a y1 h_n(z1) + b y2 h_n(z2)`` [S 3.93; R].

    With the root ``delta`` of the force balance for ``F_ref`` this is
    ``integral_x^{x+delta} (Fa(chi) - F_ref) dchi`` (``W_act`` for ``F_ref = 0``, ``W_e`` for ``Fad``).
    """
    n = polytropic_index(process, gas)
    z1, z2 = offset_ratios(x, delta, cyl)
    return (P1 * cyl.A1 * (cyl.L1o + x) * work_shape(z1, n)
            + P2 * cyl.A2 * (cyl.L2o - x) * work_shape(z2, n))


def reference_pressure(P, z, process: str, gas: Gas):
    """``P (1+z)^-n``: the chamber's pressure after the move to the reference position."""
    n = polytropic_index(process, gas)
    if process == "isothermal":
        return P / (1 + z)
    return P * sp.exp(-n * log1p(z))


def chamber_port_effort_to(P, z, process: str, gas: Gas):
    """``Phi(P, P_ref)``: ``R To ln(P/P_ref) = R To ln(1+z)`` or ``Cp (T - T_ref) = -Cp T expm1((1-gamma) ln(1+z))`` [§4.2; R]."""
    if process == "isothermal":
        return gas.R * gas.To * log1p(z)
    return -gas.Cp * temperature(P, process, gas) * expm1((1 - gas.gamma) * log1p(z))


def actuator_exergy_terms(staged, T1, T2, cyl: Cylinder, gas: Gas):
    """``(X, delta)`` of two chambers against one reservoir at ``To`` [§4.3; R].

    ``X = sum m_i [Cv (T_i - To) - To (Cp ln(T_i/To) - R ln(P_i/Pbar_i))] - Po Ap (xbar - x)`` with the
    isothermal equilibrium of the same masses. Regrouped: with ``P_i' = P_i To/T_i`` (the pressure at
    ``To`` and the same volume), ``X = sum P_i' V_i phi(T_i/To)/(gamma-1) + W_iso(x, P_1', P_2')``.
    ``staged`` is a :class:`_Staged` over ``(x, P_1', P_2')``, isothermal.
    """
    x, P1o, P2o = staged.x, staged.P1, staged.P2
    delta, z1, z2 = staged.ratios(gas.Po * cyl.Ap)
    thermal = (P1o * cyl.A1 * (cyl.L1o + x) * log_excess(relative_excess(T1, gas.To))
               + P2o * cyl.A2 * (cyl.L2o - x) * log_excess(relative_excess(T2, gas.To))) / (gas.gamma - 1)
    work = (P1o * cyl.A1 * (cyl.L1o + x) * work_shape(z1, 1) + P2o * cyl.A2 * (cyl.L2o - x) * work_shape(z2, 1))
    return thermal + work, delta


class _Staged:
    """Sympy expressions with named intermediate quantities (``let``), for the two-chamber functions.

    Sympy flattens products and powers of a substituted expression (``(c/d)^2 -> c^2 d^-2``), so
    the translated graph would lose the sharing of ``delta`` and ``z``. Here they stay symbols:
    the CasADi build translates each definition once (the adiabatic offsets by Halley steps), while
    :meth:`full` substitutes them back for the sympy reference the tests compare the C against.
    """

    def __init__(self, x, P1, P2, cyl: Cylinder, process: str, gas: Gas):
        self.x, self.P1, self.P2, self.cyl, self.process, self.gas = x, P1, P2, cyl, process, gas
        self.definitions: list[tuple[sp.Symbol, object]] = []  # sympy expr, or ("root", G)
        self._offsets: dict[sp.Expr, sp.Symbol] = {}

    @property
    def closed_form(self) -> bool:
        return self.process == "isothermal"

    def let(self, expr, name: str) -> sp.Symbol:
        symbol = sp.Symbol(f"_{name}_{len(self.definitions)}", real=True)
        self.definitions.append((symbol, expr))
        return symbol

    def offset(self, G) -> sp.Symbol:
        """``delta(G)`` (one per distinct ``G``), see :func:`derive.equilibrium.equilibrium_offset`."""
        if G not in self._offsets:
            if self.closed_form:
                cyl = self.cyl
                self._offsets[G] = self.let(isothermal_offset(self.P1 * cyl.A1, self.P2 * cyl.A2, G,
                                                              cyl.L1o + self.x, cyl.L2o - self.x), "delta")
            else:
                self._offsets[G] = self.let(("root", G), "delta")
        return self._offsets[G]

    def ratios(self, G):
        """``(delta, z1, z2)`` for the reference force ``G``."""
        delta = self.offset(G)
        z1, z2 = offset_ratios(self.x, delta, self.cyl)
        return delta, self.let(z1, "z1"), self.let(z2, "z2")

    def full(self, expr):
        """``expr`` with every intermediate substituted (closed form only)."""
        for symbol, definition in reversed(self.definitions):
            expr = expr.xreplace({symbol: definition})
        return expr

    def casadi_outputs(self, symbols: dict, outputs: dict):
        """Builder of the CasADi outputs: each definition translated once, in order."""
        def build(sx_in):
            tr = Translator({symbols[name]: sx_in[name] for name in symbols})
            for symbol, definition in self.definitions:
                if isinstance(definition, tuple):
                    _, G = definition
                    tr.memo[symbol] = equilibrium_offset(tr(self.x), tr(self.P1), tr(self.P2), tr(G),
                                                         self.cyl, self.process, self.gas)
                else:
                    tr.memo[symbol] = tr(definition)
            return {name: tr(e) for name, e in outputs.items()}
        return build


def port_fluxes(P1, P2, T1, T2, u, Ps, gas: Gas, r_lam):
    """``(Psi1(u), Psi2(u))`` of the 5/3 valve: ``mdot1 = Psi1 u``, ``mdot2 = -Psi2 u`` [S 3.83-3.84].

    ``u >= 0``: supply -> 1 and 2 -> ambient; ``u < 0``: 1 -> ambient and supply -> 2; upstream at
    the chamber temperature as in :func:`derive.valve.five_three_flows`.
    """
    Po = gas.Po
    opening = u >= 0

    def pick(if_open, if_closed):
        return sp.Piecewise((if_open, opening), (if_closed, True))

    return (mass_flux(pick(Ps, P1), pick(P1, Po), T1, gas, r_lam),
            mass_flux(pick(P2, Ps), pick(Po, P2), T2, gas, r_lam))


class _Substituted(Mapping):
    """The staged outputs with every intermediate substituted (:meth:`_Staged.full`), each built on
    first use: they are the tests' and the benchmark's sympy reference, while the C comes from the
    staged CasADi graph, so generating (and ``check-generated``) never pays sympy's substitution."""

    def __init__(self, staged: "_Staged", exprs: dict):
        self._staged, self._exprs, self._done = staged, exprs, {}

    def __getitem__(self, key):
        if key not in self._done:
            self._done[key] = self._staged.full(self._exprs[key])
        return self._done[key]

    def __iter__(self):
        return iter(self._exprs)

    def __len__(self):
        return len(self._exprs)


class StagedSpec:
    """Factory of a FunctionSpec built from a :class:`_Staged`: the C from the staged CasADi graph,
    and (closed form) the substituted sympy expressions as the reference the tests compare with."""

    @staticmethod
    def make(staged: "_Staged", *, name, doc, source, inputs, outputs, symbols, exprs):
        from .spec import FunctionSpec

        build = staged.casadi_outputs(symbols, exprs)
        if not staged.closed_form:
            return FunctionSpec(name=name, doc=doc, source=source, inputs=inputs, outputs=outputs,
                                casadi_outputs=build)
        spec = FunctionSpec(name=name, doc=doc, source=source, inputs=inputs, outputs=outputs,
                            symbols=symbols, sympy_outputs=_Substituted(staged, exprs))
        spec._function = _staged_function(spec, build)
        return spec


def _staged_function(spec, build) -> ca.Function:
    """The spec's CasADi function from the staged builder (CSE'd like FunctionSpec's own)."""
    sx_in = {p.name: ca.SX.sym(p.name, p.size) for p in spec.inputs}
    outs = build(sx_in)
    values = ca.cse([ca.densify(ca.SX(outs[p.name])) for p in spec.outputs])
    return ca.Function(spec.name, [sx_in[p.name] for p in spec.inputs], values,
                       [p.name for p in spec.inputs], [p.name for p in spec.outputs])


def functions(model) -> list:
    from .spec import FunctionSpec, Port, scalar_symbols

    gas = Gas.from_model(model)
    cyl = Cylinder.from_model(model)
    process = model.design_process
    Ps = exact(model["supply"]["Ps"])
    r_lam = exact(model["valve"]["laminar_ratio"])
    n_text = "isothermal" if process == "isothermal" else "adiabatic"
    s = scalar_symbols("P V T x xdot P1 P2 T1 T2 Fad Fad_dot mdot1 mdot2 u")
    P, V, T, x = s["P"], s["V"], s["T"], s["x"]
    P1, P2, Fad = s["P1"], s["P2"], s["Fad"]
    po_ap = gas.Po * cyl.Ap
    specs = []

    def two_chamber(name, doc, source, inputs, outputs, build):
        """A spec whose outputs need offsets: closed form (isothermal) or Halley steps (adiabatic)."""
        staged = _Staged(x, P1, P2, cyl, process, gas)
        return StagedSpec.make(staged, name=name, doc=doc, source=source, inputs=inputs, outputs=outputs,
                               symbols={p.name: s[p.name] for p in inputs}, exprs=build(staged))

    specs.append(FunctionSpec(
        name="chamber_energy",
        doc=f"stored work of one chamber against ambient, {n_text} process",
        source=("[S 3.39]" if process == "adiabatic" else "[R] satisfies S 3.51, 3.67, 3.72")
        + "; tests/test_energy.py",
        inputs=[Port("P", "Pa", "chamber pressure"), Port("V", "m^3", "chamber volume")],
        outputs=[Port("W", "J", "m W_m(P, Po), >= 0, zero at P = Po")],
        symbols={"P": P, "V": V},
        sympy_outputs={"W": chamber_work(P, V, process, gas)},
    ))
    specs.append(FunctionSpec(
        name="chamber_port_effort",
        doc=f"fluid-port effort of one chamber ({'R To ln(P/Po)' if process == 'isothermal' else 'Cp (T - To)'})",
        source="[S 3.58, 3.67, 3.71, 3.72]; identity proved in tests/test_energy.py",
        inputs=[Port("P", "Pa", "chamber pressure")],
        outputs=[Port("Phi", "J/kg", "dW_act/dm at fixed volume")],
        symbols={"P": P},
        sympy_outputs={"Phi": chamber_effort(P, process, gas)},
    ))
    specs.append(FunctionSpec(
        name="chamber_exergy",
        doc="maximum extractable work of one chamber against the ambient (closed-system exergy)",
        source="[R] THEORY 4.3; tests/test_energy.py",
        inputs=[Port("P", "Pa", "chamber pressure"), Port("T", "K", "chamber temperature"),
                Port("V", "m^3", "chamber volume")],
        outputs=[Port("X", "J", ">= 0, zero at (Po, To)")],
        symbols={"P": P, "T": T, "V": V},
        sympy_outputs={"X": chamber_exergy(P, T, V, gas)},
    ))
    specs.append(FunctionSpec(
        name="chamber_flow_exergy",
        doc="flow exergy: the fluid-port effort of the exergy",
        source="[R] THEORY 4.3; tests/test_energy.py",
        inputs=[Port("P", "Pa", "chamber pressure"), Port("T", "K", "chamber temperature")],
        outputs=[Port("psi", "J/kg", "Cp (T - To) - To (Cp ln(T/To) - R ln(P/Po))")],
        symbols={"P": P, "T": T},
        sympy_outputs={"psi": flow_exergy(P, T, gas)},
    ))

    state_ports = [Port("x", "m", "piston position in [0, stroke]"), Port("P1", "Pa", "chamber 1 pressure"),
                   Port("P2", "Pa", "chamber 2 pressure")]
    root_text = "closed-form root" if process == "isothermal" else "bracketed Halley root"
    n = polytropic_index(process, gas)

    def stored(staged, G):
        delta, z1, z2 = staged.ratios(G)
        W = (P1 * cyl.A1 * (cyl.L1o + x) * work_shape(z1, n) + P2 * cyl.A2 * (cyl.L2o - x) * work_shape(z2, n))
        return W, x + delta, reference_pressure(P1, z1, process, gas), reference_pressure(P2, z2, process, gas)

    def actuator_energy(staged):
        W, xbar, Pb1, Pb2 = stored(staged, po_ap)
        return {"W": W, "xbar": xbar, "Pbar1": Pb1, "Pbar2": Pb2}

    specs.append(two_chamber(
        "actuator_energy", f"stored work of both chambers against their equilibrium ({root_text})",
        "[S 3.85, 3.90-3.93]; root and W [R] tests/test_equilibrium.py, tests/test_energy_two_chamber.py",
        state_ports,
        [Port("W", "J", "W_act >= 0, zero at x = xbar"), Port("xbar", "m", "equilibrium position"),
         Port("Pbar1", "Pa", "chamber 1 pressure at xbar"), Port("Pbar2", "Pa", "chamber 2 pressure at xbar")],
        actuator_energy))

    def force_error_energy(staged):
        W, xd, P1d, P2d = stored(staged, po_ap + Fad)
        return {"We": W, "xd": xd, "P1d": P1d, "P2d": P2d}

    specs.append(two_chamber(
        "force_error_energy", f"force-error energy W_e and virtual position x_d ({root_text})",
        "[R] THEORY 5; tests/test_energy_two_chamber.py",
        state_ports + [Port("Fad", "N", "desired actuator force")],
        [Port("We", "J", ">= 0, zero iff Fa = Fad"), Port("xd", "m", "virtual position where Fa = Fad"),
         Port("P1d", "Pa", "chamber 1 pressure at xd"), Port("P2d", "Pa", "chamber 2 pressure at xd")],
        force_error_energy))

    exergy_inputs = [Port("x", "m", "piston position in [0, stroke]"), Port("P1", "Pa", "chamber 1 pressure"),
                     Port("T1", "K", "chamber 1 temperature"), Port("P2", "Pa", "chamber 2 pressure"),
                     Port("T2", "K", "chamber 2 temperature")]
    iso_staged = _Staged(x, None, None, cyl, "isothermal", gas)
    iso_staged.P1 = iso_staged.let(P1 * gas.To / s["T1"], "P1o")
    iso_staged.P2 = iso_staged.let(P2 * gas.To / s["T2"], "P2o")
    X, delta_x = actuator_exergy_terms(iso_staged, s["T1"], s["T2"], cyl, gas)
    specs.append(StagedSpec.make(
        iso_staged, name="actuator_exergy",
        doc="maximum extractable work of both chambers against one reservoir at To",
        source="[R] THEORY 4.3; tests/test_energy_two_chamber.py",
        inputs=exergy_inputs,
        outputs=[Port("X", "J", ">= 0, zero at (xbar, To, To)"),
                 Port("xbar", "m", "isothermal equilibrium of the masses at To")],
        symbols={p.name: s[p.name] for p in exergy_inputs},
        exprs={"X": X, "xbar": x + delta_x}))

    T1 = temperature(P1, process, gas)
    T2 = temperature(P2, process, gas)

    def efforts(staged, G):
        delta, z1, z2 = staged.ratios(G)
        return (chamber_port_effort_to(P1, z1, process, gas), chamber_port_effort_to(P2, z2, process, gas), delta)

    def port_gains(staged):
        Psi1, Psi2 = port_fluxes(P1, P2, T1, T2, s["u"], Ps, gas, r_lam)
        Phi1, Phi2, _ = efforts(staged, po_ap)
        Phi1e, Phi2e, _ = efforts(staged, po_ap + Fad)
        return {"gamma1": Psi1 * Phi1 - Psi2 * Phi2, "gamma3": Psi1 * Phi1e - Psi2 * Phi2e}

    specs.append(two_chamber(
        "port_gains", "air power per unit valve opening into W_act (gamma1) and W_e (gamma3), 5/3 valve",
        "[R] THEORY 4.2, 5; tests/test_energy_two_chamber.py",
        state_ports + [Port("Fad", "N", "desired actuator force"),
                       Port("u", "m^2", "signed opening; its sign selects the valve branch")],
        [Port("gamma1", "W/m^2", "dW_act/dt = gamma1 u - Fa x'"),
         Port("gamma3", "W/m^2", "dW_e/dt = gamma3 u - (Fa - Fad) x' - Fad' (xd - x)")],
        port_gains))

    def energy_rates(staged):
        Fa = cyl.force(P1, P2, gas.Po)
        Phi1, Phi2, _ = efforts(staged, po_ap)
        Phi1e, Phi2e, delta_d = efforts(staged, po_ap + Fad)
        m1, m2, xdot = s["mdot1"], s["mdot2"], s["xdot"]
        return {"W_dot": m1 * Phi1 + m2 * Phi2 - Fa * xdot,
                "We_dot": m1 * Phi1e + m2 * Phi2e - (Fa - Fad) * xdot - s["Fad_dot"] * delta_d}

    specs.append(two_chamber(
        "energy_rates", "rates of W_act and W_e from the chamber inflows and the piston velocity",
        "[R] THEORY 4.2, 5; tests/test_energy_two_chamber.py",
        [Port("x", "m", "piston position in [0, stroke]"), Port("xdot", "m/s", "piston velocity"),
         Port("P1", "Pa", "chamber 1 pressure"), Port("P2", "Pa", "chamber 2 pressure"),
         Port("Fad", "N", "desired actuator force"), Port("Fad_dot", "N/s", "its rate"),
         Port("mdot1", "kg/s", "inflow into chamber 1"), Port("mdot2", "kg/s", "inflow into chamber 2")],
        [Port("W_dot", "W", "dW_act/dt"), Port("We_dot", "W", "dW_e/dt")],
        energy_rates))
    return specs
