"""Code generation: sympy to CasADi, named Functions, C emission and compilation."""
