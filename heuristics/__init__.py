"""Heuristics: OGA, its operators, baselines and local search."""
