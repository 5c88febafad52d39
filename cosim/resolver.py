"""What a scenario's ``fmu:`` names: the path of a .fmu file, or a name an application knows.

The master has no FMUs of its own. An application offers named FMUs through a
:class:`Resolver`, registered with :func:`register` or found through the entry-point group
``cosim.fmu_resolvers`` (singletrack's FMUs come that way, built on first use).
"""

import warnings
from collections.abc import Callable
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path

from .errors import UserError

ENTRY_POINT_GROUP = "cosim.fmu_resolvers"


@dataclass(frozen=True)
class Resolver:
    """Named FMUs: ``names`` and ``path(name)``, which raises :class:`UserError` if it cannot
    provide the FMU (e.g. a build that failed)."""

    names: tuple
    path: Callable[[str], Path]


_registered: list = []
_discovered: list | None = None


def register(resolver: Resolver):
    """Offer ``resolver``'s FMUs to every scenario of this process (first registered wins)."""
    _registered.append(resolver)


def resolvers() -> list:
    """The registered resolvers, then those of the installed entry points."""
    global _discovered
    if _discovered is None:
        _discovered = []
        for point in entry_points(group=ENTRY_POINT_GROUP):
            try:
                _discovered.append(point.load())
            except Exception as error:  # noqa: BLE001 (a broken plug-in must not break the master)
                warnings.warn(f"FMU resolver {point.name} ({point.value}) cannot be loaded: {error}")
    return _registered + _discovered


def known_names() -> list:
    return [name for resolver in resolvers() for name in resolver.names]


def resolve(fmu: str, folder: Path) -> Path:
    """The .fmu file ``fmu`` names: a path relative to ``folder``, or a resolver's FMU."""
    if fmu.endswith(".fmu") and (folder / fmu).is_file():
        return (folder / fmu).resolve()
    for resolver in resolvers():
        if fmu in resolver.names:
            return resolver.path(fmu)
    path = (folder / fmu).resolve()
    if path.suffix != ".fmu" or not path.is_file():
        names = known_names()
        offer = f"one of {', '.join(names)} or " if names else ""
        raise UserError(f"unknown FMU '{fmu}'; use {offer}the path of a .fmu file (relative to {folder})")
    return path
