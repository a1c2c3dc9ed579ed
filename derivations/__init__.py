"""The bundled laws: one module per paper's law, each declaring its ``CASE`` (:class:`dzsym.Case`).

Each module declares its law once, ``CASE = declare(...)`` (:func:`dzsym.derive.declare.declare`):
the paper's example plant, the command and the update laws, the design values, the hypotheses and
the claims, findings included; the derivation, the closed loop, ``V`` and the rest of the ``CASE``
are derived from them.
It installs as ``dzsym.bundled`` (the repository keeps it at its top level); only :mod:`dzsym.load`
imports it.
"""

#: The bundled laws, in the order they are reported.
BUNDLED = ("wang2004", "sato2005", "jasim_t1", "jasim_t2")

#: The papers' experiments (modules of :mod:`dzsym.experiments`): the laws each one runs, in the
#: order its ``run`` takes them, and the simulated seconds of its short run in ``dzsym check`` (the
#: papers' are 50 s and 12 s).
EXPERIMENTS = {
    "paper001": {"cases": ("wang2004", "sato2005"), "check_t_final": 3.0},
    "paper000": {"cases": ("jasim_t1", "jasim_t2"), "check_t_final": 2.0},
}
