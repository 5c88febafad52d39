"""The FMI 2.0 scalar types, once: fmpy's accessor suffix and C type for each, the numpy
type of a result column, the SSP connector type, and how a value from a scenario, Python
or a command line becomes one.
"""

from dataclasses import dataclass

import numpy as np
from fmpy.fmi2 import fmi2Boolean, fmi2Integer, fmi2Real


@dataclass(frozen=True)
class FmiType:
    accessor: str  # fmpy's get/set suffix: getReal, fmi2GetInteger, ...
    c_type: object  # the ctypes type of a value buffer (None: not buffered)
    numpy: object  # the type of a result column, as fmpy.simulate_fmu's (None: not recorded)
    ssp: str  # the SSP 1.0 connector and parameter element


TYPES = {
    "Real": FmiType("Real", fmi2Real, np.float64, "Real"),
    "Integer": FmiType("Integer", fmi2Integer, np.int32, "Integer"),
    "Enumeration": FmiType("Integer", fmi2Integer, np.int32, "Integer"),
    "Boolean": FmiType("Boolean", fmi2Boolean, np.bool_, "Boolean"),
    "String": FmiType("String", None, None, "String"),
}
NUMERIC = ("Real", "Integer", "Enumeration", "Boolean")  # what can be connected and recorded


def typed(variable, value, text: bool = False):
    """``value`` as ``variable``'s type: an Enumeration also by its item's name, a whole float
    as an Integer; with ``text`` (a command line's values) text is parsed as the type. Raises
    ValueError with a message that names the variable and the expected kind of value."""
    kind = variable.type
    if getattr(value, "ndim", None) == 0:  # a numpy scalar
        value = value.item()
    if isinstance(value, str) and kind == "Enumeration":
        value = _enumeration_item(variable, value.strip(), text)
    elif isinstance(value, str) and kind != "String" and text:
        value = _parse(kind, value.strip())
    if kind == "Real" and isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if kind == "Integer" and isinstance(value, float) and value.is_integer():
        return int(value)
    if kind in ("Integer", "Enumeration") and isinstance(value, int) and not isinstance(value, bool):
        if not -2 ** 31 <= value < 2 ** 31:
            raise ValueError(f"{value} is out of an FMI Integer's range for {variable.name} "
                             f"(-2147483648 to 2147483647)")
        return _checked_item(variable, value) if kind == "Enumeration" else value
    if kind == "Boolean" and isinstance(value, bool):
        return value
    if kind == "String" and isinstance(value, str):
        return value
    raise ValueError(f"{value!r} is not {'an' if kind[0] in 'EI' else 'a'} {kind} value for {variable.name}")


def _items(variable) -> dict:
    """An Enumeration's items that the variable admits (its min and max), name -> value."""
    declared = getattr(variable, "declaredType", None)
    low = int(float(variable.min)) if getattr(variable, "min", None) is not None else -2 ** 31
    high = int(float(variable.max)) if getattr(variable, "max", None) is not None else 2 ** 31
    return {item.name: int(item.value) for item in getattr(declared, "items", None) or []
            if low <= int(item.value) <= high}


def _enumeration_item(variable, name, text):
    """An Enumeration's value by its item's name (or, with ``text``, its number as text)."""
    items = _items(variable)
    if name in items:
        return items[name]
    value = _parse("Enumeration", name) if text else name
    if isinstance(value, str) and items:
        raise ValueError(f"'{name}' is not an item of {variable.declaredType.name} for {variable.name}: "
                         f"use one of {', '.join(items)}")
    return value


def _checked_item(variable, value: int) -> int:
    items = _items(variable)
    if items and value not in items.values():
        raise ValueError(f"{value} is not an item of {variable.declaredType.name} for {variable.name}: use one "
                         f"of {', '.join(f'{v} ({n})' for n, v in items.items())}")
    return value


def _parse(kind, text):
    """Text as a number or a Boolean; left as text when it is not one (the check then fails)."""
    if kind == "Boolean":
        return {"true": True, "false": False, "1": True, "0": False}.get(text.lower(), text)
    try:
        return int(text) if kind in ("Integer", "Enumeration") else float(text)
    except ValueError:
        return text
