"""The FMI scalar types, once: for FMI 2.0 and 3.0, fmpy's accessor suffix and the C type
of each, the kind the master treats it as (Real, Integer, Enumeration, Boolean, String; an
SSP connector's type too) and the numpy type of a result column; and how a value from a
scenario, Python or a command line becomes one.
"""

import ctypes
from dataclasses import dataclass

import numpy as np
from fmpy.fmi2 import fmi2Boolean, fmi2Integer, fmi2Real


@dataclass(frozen=True)
class FmiType:
    accessor: str  # fmpy's get/set suffix: getReal, fmi2GetInteger, fmi3GetFloat64, ...
    c_type: object  # the ctypes type of a value buffer
    numpy: object  # the type of a result column, as fmpy.simulate_fmu's (None: not recorded)
    kind: str  # what the master treats it as: Real, Integer, Enumeration, Boolean or String


#: FMI 2.0's types.
TYPES = {
    "Real": FmiType("Real", fmi2Real, np.float64, "Real"),
    "Integer": FmiType("Integer", fmi2Integer, np.int32, "Integer"),
    "Enumeration": FmiType("Integer", fmi2Integer, np.int32, "Enumeration"),
    "Boolean": FmiType("Boolean", fmi2Boolean, np.bool_, "Boolean"),
    "String": FmiType("String", ctypes.c_char_p, None, "String"),
}

#: FMI 3.0's scalar types (not Binary and Clock); enumerations travel as Int64.
TYPES3 = {
    "Float64": FmiType("Float64", ctypes.c_double, np.float64, "Real"),
    "Float32": FmiType("Float32", ctypes.c_float, np.float32, "Real"),
    **{f"{sign}Int{bits}": FmiType(f"{sign}Int{bits}", getattr(ctypes, f"c_{sign.lower()}int{bits}"),
                                  getattr(np, f"{sign.lower()}int{bits}"), "Integer")
       for sign in ("", "U") for bits in (8, 16, 32, 64)},
    "Enumeration": FmiType("Int64", ctypes.c_int64, np.int64, "Enumeration"),
    "Boolean": FmiType("Boolean", ctypes.c_bool, np.bool_, "Boolean"),
    "String": FmiType("String", ctypes.c_char_p, None, "String"),
}

NUMERIC = ("Real", "Integer", "Enumeration", "Boolean")  # the kinds that can be connected and recorded


def types_of(fmi_version: str) -> dict:
    """The type table of an FMU of ``fmi_version`` ("2.0", "3.0")."""
    return TYPES3 if fmi_version.startswith("3") else TYPES


def fmi_type(name: str) -> FmiType:
    """The type of this name, for its kind and column (the name tells FMI 2.0's and 3.0's
    apart, but for Boolean, String and Enumeration: FMI 2.0's then, so an FMI 3.0 Enumeration,
    an Int64, is checked and recorded as an int32)."""
    return TYPES.get(name) or TYPES3[name]


def kind_of(variable) -> str:
    """What the master treats a model variable as: Real, Integer, Enumeration, Boolean, String;
    else Array (an FMI 3.0 variable with dimensions), Binary or Clock, which it does not handle."""
    if getattr(variable, "dimensions", None):
        return "Array"
    found = TYPES.get(variable.type) or TYPES3.get(variable.type)
    return found.kind if found else variable.type


def typed(variable, value, text: bool = False):
    """``value`` as ``variable``'s type: an Enumeration also by its item's name, a whole float
    as an Integer; with ``text`` (a command line's values) text is parsed as the type. Raises
    ValueError with a message that names the variable and the expected kind of value."""
    kind = kind_of(variable)
    if getattr(value, "ndim", None) == 0:  # a numpy scalar
        value = value.item()
    if isinstance(value, str) and kind == "Enumeration":
        value = _enumeration_item(variable, value.strip(), text)
    elif isinstance(value, str) and kind != "String" and text:
        value = _parse(kind, value.strip())
    if kind == "Real" and isinstance(value, (int, float)) and not isinstance(value, bool):
        return _within_range(variable, float(value))
    if kind == "Integer" and isinstance(value, float) and value.is_integer():
        value = int(value)
    if kind in ("Integer", "Enumeration") and isinstance(value, int) and not isinstance(value, bool):
        limits = np.iinfo(fmi_type(variable.type).numpy)
        if not limits.min <= value <= limits.max:
            raise ValueError(f"{value} is out of the range of {variable.name}'s type {variable.type} "
                             f"({limits.min} to {limits.max})")
        return _checked_item(variable, value) if kind == "Enumeration" else _within_range(variable, value)
    if kind == "Boolean" and isinstance(value, bool):
        return value
    if kind == "String" and isinstance(value, str):
        return value
    raise ValueError(f"{value!r} is not {'an' if kind[0] in 'EI' else 'a'} {kind} value for {variable.name}")


def _within_range(variable, value):
    """``value`` if it lies within the variable's min and max (its declared type's if it has none)."""
    declared = getattr(variable, "declaredType", None)
    low, high = (_bound(variable, bound) if _bound(variable, bound) is not None else _bound(declared, bound)
                 for bound in ("min", "max"))
    if (low is not None and value < float(low)) or (high is not None and value > float(high)):
        low, high = (float(b) if b is not None else None for b in (low, high))
        rule = f"lie in [{low:g}, {high:g}]" if low is not None and high is not None else \
            f"be >= {low:g}" if low is not None else f"be <= {high:g}"
        raise ValueError(f"{value:g} is out of {variable.name}'s range: it must {rule} (its min and max)")
    return value


def _bound(holder, name):
    return getattr(holder, name, None) if holder is not None else None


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
