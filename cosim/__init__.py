"""The singletrack co-simulation master, built on fmpy.

``cosim.run(scenario)`` runs a scenario file and returns its :class:`Results`;
the ``singletrack`` command (:mod:`cosim.cli`) does the same from a shell.
"""

__all__ = ["run", "Results", "RunError"]


def __getattr__(name):
    # Imported on first use: the CSV writer process imports cosim.observer alone, quickly.
    if name in __all__:
        from . import execution
        return getattr(execution, name)
    raise AttributeError(f"module 'cosim' has no attribute {name!r}")
