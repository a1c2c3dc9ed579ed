"""The bundled derivations: one module per paper's law, the single source of every law.

Each module defines ``LAW`` (the law, pointwise), ``derivations()`` (the pointwise derivations and
their claims, findings included) and ``closed_loop(**options)`` (the law on the paper's example
plant, for code generation and simulation).
"""

BUNDLED = ("wang2004", "sato2005", "jasim_t1", "jasim_t2")
