"""singletrack's FMUs for the master: a scenario's ``fmu: ReactionWheelBody`` is built on
first use (see :mod:`fmus.build`). Registered through the ``cosim.fmu_resolvers`` entry point."""

from pathlib import Path

from cosim.errors import UserError
from cosim.resolver import Resolver
from fmus import FMU_NAMES


def fmu_path(name: str) -> Path:
    from fmus.build import BuildError, fmu_path as build
    try:
        return build(name)
    except BuildError as error:
        raise UserError(str(error)) from None


RESOLVER = Resolver(FMU_NAMES, fmu_path)
