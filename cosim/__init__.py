"""The singletrack co-simulation master, built on fmpy.

``cosim.run(scenario)`` runs a scenario file and returns its :class:`Results`;
the ``singletrack`` command (:mod:`cosim.cli`) does the same from a shell.
"""

from .execution import Results, RunError, run

__all__ = ["run", "Results", "RunError"]
