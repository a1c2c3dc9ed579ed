"""Code generation: the sympy-to-CasADi printer, named Functions, C emission and compilation.

``config`` holds the settings (CodeGenerator options, compiler flags, cache); ``to_casadi`` the
printer; ``functions`` the named Functions of a closed loop; ``build`` compiles C; ``emit`` writes
the committed files and manifests; ``adaptive`` the compiled Dormand-Prince integrator with the
law's switching surfaces as events (its C driver is ``adaptive_driver.c``). The public names are re-exported lazily by :mod:`dzsym`.
"""
