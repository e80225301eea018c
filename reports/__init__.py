"""Experiment campaigns, tables and figures."""
