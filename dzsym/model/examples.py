"""The papers' two example plants with the values their simulations use.

Each example bundles a plant, the true parameter values (known to a simulation, never to the
controller), the dead zone and its known bounds, the reference, the initial state and the
initial estimates. Values the papers do not state are marked as ours in the field ``choices``. The
design values of each law are its own, stated once in its module (``derivations/``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import sympy as sp

from dzsym.errors import ModelError
from dzsym.model.deadzone import DeadZone, DeadZoneBounds
from dzsym.model.plants import PlantA, PlantB

__all__ = ["MAX_STEPS", "Example", "Horizons", "wang2004_example", "lugre_link_example", "bundled_examples", "LUGRE_READING"]

#: The most steps of one run, ``t_final / dt`` (2**53: the largest count a double holds exactly). Here,
#: beside the horizons, rather than in :mod:`dzsym.simulate.integrate`, so that the command line checks
#: ``--t-final`` without importing the integrator (CasADi and the compiled code: half a second of
#: ``dzsym verify``).
MAX_STEPS = float(2**53)


@dataclass(frozen=True)
class Horizons:
    """Simulated seconds and RK4 step a closed loop on a plant is run with.

    Parameters
    ----------
    dt : float
        The RK4 step (chosen for the plant's stiffest transient from its initial state).
    t_final : float
        ``dzsym simulate`` and ``dzsym sweep``'s default horizon.
    check : float
        The horizon of each property draw in ``dzsym check`` and the default property tests.
    limits : dict, optional
        ``{signal name: bound}``: a run of the case counts as blown up when ``|signal|`` exceeds its
        bound (:data:`dzsym.simulate.integrate.DEFAULT_LIMIT` for every signal not named). Kept as
        sorted ``(name, bound)`` pairs, so the horizons stay hashable; ``dict(horizons.limits)`` reads
        them. The command line's ``--limit NAME=VALUE`` adds to them.
    """

    dt: float
    t_final: float
    check: float
    limits: tuple = ()

    def __post_init__(self):
        for label in ("dt", "t_final", "check"):
            value = getattr(self, label)
            if isinstance(value, bool) or not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ModelError(f"horizons {label}={value!r} must be a finite number > 0")
        try:
            pairs = dict(self.limits)
        except (TypeError, ValueError):
            raise ModelError(f"horizons limits={self.limits!r} must be a dict of signal name: bound") from None
        for name, bound in pairs.items():
            if not isinstance(name, str) or not name:
                raise ModelError(f"horizons limits: the signal name {name!r} must be a non-empty string")
            if isinstance(bound, bool) or not (isinstance(bound, (int, float)) and math.isfinite(bound) and bound > 0):
                raise ModelError(f"horizons limits[{name!r}]={bound!r} must be a finite number > 0")
        object.__setattr__(self, "limits", tuple(sorted((name, float(bound)) for name, bound in pairs.items())))


@dataclass(frozen=True)
class Example:
    """A plant with everything a simulation of it needs."""

    name: str
    source: str
    plant: PlantA | PlantB
    true_values: dict
    dead_zone: DeadZone
    bounds: DeadZoneBounds
    reference: sp.Expr
    initial_state: tuple
    initial_estimates: dict = field(default_factory=dict)
    state_box: dict = field(default_factory=dict)
    tied_states: dict = field(default_factory=dict)
    horizons: Horizons | None = None
    choices: dict = field(default_factory=dict)
    #: ``{true parameter: (low, high)}``: what a controller on its target may assume of the plant
    #: (the runtime monitor's box; the dead zone's is ``bounds``).
    parameter_ranges: dict = field(default_factory=dict)

    @property
    def time(self) -> sp.Symbol:
        return self.plant.time


def wang2004_example() -> Example:
    """Paper 001 eq. (22) (from Wang, Su and Hong 2004) with section V's values.

    Notes
    -----
    The text lost the derivative dots; we read eq. (22) as
    ``x'' = a1 (1 - e^-x)/(1 + e^-x) - a2 (x'^2 + 2x) sin(x') - 0.5 a3 x sin(3t) + b u``, which in
    class A form (``x'' + sum a_i Y_i = b u``) gives the regressors below.
    """
    t = sp.Symbol("t", real=True)
    x1, x2 = sp.symbols("x_1 x_2", real=True)
    a1, a2, a3 = sp.symbols("a_1 a_2 a_3", real=True)
    b = sp.Symbol("b", positive=True)
    regressors = (
        -(1 - sp.exp(-x1)) / (1 + sp.exp(-x1)),
        (x2**2 + 2 * x1) * sp.sin(x2),
        sp.Rational(1, 2) * x1 * sp.sin(3 * t),
    )
    plant = PlantA("wang2004", (x1, x2), (a1, a2, a3), regressors, b, t)
    return Example(
        name="wang2004",
        source="paper 001 eq. (22) and section V",
        plant=plant,
        true_values={a1: 1.0, a2: 1.0, a3: 1.0, b: 1.0},
        dead_zone=DeadZone(b_r=0.5, b_l=-0.6, m_r=1.0),
        bounds=DeadZoneBounds(b_r=(0.1, 0.6), b_l=(-0.7, -0.1), m=(0.85, 1.25)),
        reference=sp.Rational(5, 2) * sp.sin(t),
        initial_state=(-2.5, 3.5),
        initial_estimates={"case 1": 0.85, "case 2": 0.35},
        # Initial states drawn by sweeps and property tests: x(0) = [-2.5, 3.5] lies inside.
        state_box={"x_1": (-3.0, 3.0), "x_2": (-4.0, 4.0)},
        # dt: the first 0.1 s from x(0) drives x_2 to ~40 and the regressor (x_2^2 + 2 x_1) sin x_2 makes
        # the loop stiff; at dt = 1e-4 RK4's error at the dead-zone kinks shows as a rise of V of ~1e-5.
        horizons=Horizons(dt=2.5e-5, t_final=2.0, check=1.5),
        # ours, not paper 001's: each true value known to within 50%
        parameter_ranges={a1: (0.5, 1.5), a2: (0.5, 1.5), a3: (0.5, 1.5), b: (0.5, 1.5)},
        choices={
            "gamma_inf, h": "not stated by paper 001; law S's gamma_inf = 0.1, h = 1 satisfy its HJI "
            "condition (13) with k_d = 10, delta = 0.01 (derivations/sato2005.py)",
        },
    )


#: The reading of paper 000's lost symbols: the eight values in the order the text lists them,
#: inertia first (the value 3.4 for J, 0.01 for the Stribeck velocity v_s).
LUGRE_READING = {
    "J": 3.4,
    "sigma_0": 340.0,
    "sigma_1": 11.0,
    "sigma_2": 1.557,
    "sigma_3": 0.14,
    "F_s": 5.0,
    "F_c": 10.0,
    "v_s": 0.01,
}


def lugre_link_example() -> Example:
    """Paper 000 section 4: a single link with LuGre friction and a dead zone, in class B form.

    Notes
    -----
    ``J q'' = u - F``, ``F = sigma1 z + sigma2 z' + sigma3 q'``, ``z' = q' - sigma0 |q'| z / g(q')``,
    ``g(q') = F_c + (F_s - F_c) exp(-(q'/v_s)^2)``. Class B form: ``x = [q, q']``, ``w = 1/J``,
    ``Theta = [sigma1, sigma2, sigma3]``, ``Z = [z, z]`` (two observers of one z),
    ``f = [0, -q', -q']``, ``G = [[-1, 0, 0], [0, sigma0 |q'|/g, 0]]``,
    ``B = diag(-sigma0 |q'|/g)`` twice, ``a = [q', q']``.

    The text lost which of its eight values (3.4, 340, 11, 1.557, 0.14, 5, 10, 0.01) belongs to
    which symbol. We read them in the order it names the symbols, inertia first:
    :data:`LUGRE_READING`. The last value 0.01 is then the Stribeck velocity and J = 3.4 a plausible
    link inertia; with it F_s < F_c, unusual but harmless (g stays between 5 and 10). Under this
    reading the paper's projection upper bounds (0.04, 0.2, 0.1) exclude the true
    ``|Psi| = Theta/m``: :func:`dzsym.model.conditions.check_projection_bounds` reports it.
    """
    t = sp.Symbol("t", real=True)
    q, qd = sp.symbols("q qdot", real=True)
    z1, z2 = sp.symbols("z_1 z_2", real=True)
    s1, s2, s3 = sp.symbols("sigma_1 sigma_2 sigma_3", positive=True)
    r = {name: sp.nsimplify(value) for name, value in LUGRE_READING.items()}
    g = r["F_c"] + (r["F_s"] - r["F_c"]) * sp.exp(-((qd / r["v_s"]) ** 2))
    coupling = r["sigma_0"] * sp.Abs(qd) / g
    plant = PlantB(
        name="lugre_link",
        states=(q, qd),
        unmeasured=(z1, z2),
        parameters=(s1, s2, s3),
        parameter_signs=(1, 1, 1),
        input_gain=1 / r["J"],
        f0=sp.S.Zero,
        f=(0, -qd, -qd),
        G=[[-1, 0, 0], [0, coupling, 0]],
        B=[[-coupling, 0], [0, -coupling]],
        a=(qd, qd),
        time=t,
    )
    return Example(
        name="lugre_link",
        source="paper 000 section 4 (symbols reconstructed, see LUGRE_READING)",
        plant=plant,
        true_values={s1: r["sigma_1"], s2: r["sigma_2"], s3: r["sigma_3"]},
        dead_zone=DeadZone(b_r=0.5, b_l=-0.6, m_r=1.0),
        bounds=DeadZoneBounds(b_r=(0.1, 0.6), b_l=(-0.7, -0.1), m=(0.85, 1.25)),
        reference=sp.sin(sp.Rational(2, 5) * t),
        initial_state=(0.5, 0.0, 0.0, 0.0),
        initial_estimates={"Phi": 1.1, "Psi": (0.001, 0.001, 0.001), "beta": 0.0, "Z_hat": (0.0, 0.0)},
        # q(0) = 0.5 lies inside; z (the true bristle deflection, observed twice) stays within the LuGre
        # model's steady-state range |z| <= F_c/sigma_0 ~ 0.03.
        state_box={"q": (-1.0, 1.0), "qdot": (-0.5, 0.5), "z_1": (-0.02, 0.02), "Zhat_1": (-0.02, 0.02),
                   "Zhat_2": (-0.02, 0.02)},
        tied_states={"z_2": "z_1"},
        horizons=Horizons(dt=1e-4, t_final=12.0, check=3.0),
        # ours, not paper 000's: each friction parameter known to within 25%
        parameter_ranges={s: (0.75 * float(r[str(s)]), 1.25 * float(r[str(s)])) for s in (s1, s2, s3)},
        choices={
            "symbols": "the eight values read in the text's order, inertia first (LUGRE_READING)",
            "x(0)": "q(0) = 0.5 (the text's 'initial values 0.5 and 1.1 for [lost] and Phi'), q'(0) = 0, z(0) = 0",
            "lambda, eps": "the text's 'values 0.01 and 5' read as eps = 0.01, lambda = 5",
            "k_d, eta, Gamma, gamma_beta, P_z, beta_max": "not stated by paper 000; ours",
            "Psi_hat(0)": "paper 000 starts Psi_hat at 0, below its own lower edge 0.001; we start at the "
            "lower edge so that the estimates start inside their sets, as the theorems assume",
            "dead zone": "as in paper 001 (b_r = 0.5, b_l = -0.6, m = 1) with the same bounds",
        },
    )


def bundled_examples() -> dict:
    """The two bundled examples by name."""
    return {example.name: example for example in (wang2004_example(), lugre_link_example())}
