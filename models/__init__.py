"""Exact and bounded solvers: brute force, MIP (Pyomo + HiGHS), OR-Tools routing."""
