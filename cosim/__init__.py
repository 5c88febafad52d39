"""A co-simulation master for FMI 2.0 co-simulation FMUs, built on fmpy.

``cosim.run(scenario)`` runs a scenario (a YAML file, an SSP package or a mapping of the
same schema) and returns its :class:`Results`; ``cosim.prepare(scenario)`` checks it and
extracts its FMUs once, for many runs. FMU names other than paths come from resolvers
(:mod:`cosim.resolver`) that applications register.
"""

__all__ = ["run", "prepare", "Prepared", "Results", "RunError", "ScenarioError"]


def __getattr__(name):
    # Imported on first use: the CSV writer process imports cosim.recording alone, quickly.
    if name in __all__:
        from . import api
        return getattr(api, name)
    raise AttributeError(f"module 'cosim' has no attribute {name!r}")
