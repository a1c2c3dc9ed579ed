"""Derivations: the user-facing declaration of a closed loop, its Lyapunov candidate and its claims."""
