"""Error types for bad input.

Every problem with user input (files, parameters, plans) is raised as an
:class:`EdvrpError` whose message is one line naming the offending field and
the problem. The CLI turns it into that line on stderr and exit code 2.
"""

from __future__ import annotations


class EdvrpError(ValueError):
    """Bad input: the message is one line naming the field and the problem."""


class InvalidSolution(EdvrpError):
    """A plan that violates the problem's constraints (names line or machine)."""
