"""The FMI 2.0 scalar types, once: fmpy's accessor suffix and C type for each, the SSP
connector type, and how a value from a scenario, Python or a command line becomes one.
"""

from dataclasses import dataclass

from fmpy.fmi2 import fmi2Boolean, fmi2Integer, fmi2Real


@dataclass(frozen=True)
class FmiType:
    accessor: str  # fmpy's get/set suffix: getReal, fmi2GetInteger, ...
    c_type: object  # the ctypes type of a value buffer (None: not buffered)
    ssp: str  # the SSP 1.0 connector and parameter element


TYPES = {
    "Real": FmiType("Real", fmi2Real, "Real"),
    "Integer": FmiType("Integer", fmi2Integer, "Integer"),
    "Enumeration": FmiType("Integer", fmi2Integer, "Integer"),
    "Boolean": FmiType("Boolean", fmi2Boolean, "Boolean"),
    "String": FmiType("String", None, "String"),
}
NUMERIC = ("Real", "Integer", "Enumeration", "Boolean")  # what can be connected and recorded


def typed(variable, value):
    """``value`` as ``variable``'s type; text (a command line's) is parsed. Raises
    ValueError with a message that names the variable and the expected kind of value."""
    kind = variable.type
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):  # a numpy scalar
        value = value.item()
    if isinstance(value, str) and kind == "Enumeration":
        value = _enumeration_item(variable, value.strip())
    elif isinstance(value, str) and kind != "String":
        value = _parse(kind, value.strip())
    if kind == "Real" and isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if kind in ("Integer", "Enumeration") and isinstance(value, int) and not isinstance(value, bool):
        return value
    if kind == "Boolean" and isinstance(value, bool):
        return value
    if kind == "String" and isinstance(value, str):
        return value
    raise ValueError(f"{value!r} is not {'an' if kind[0] in 'EI' else 'a'} {kind} value for {variable.name}")


def _enumeration_item(variable, text):
    """An Enumeration's value by its item's name (or its number as text)."""
    declared = getattr(variable, "declaredType", None)
    items = {item.name: int(item.value) for item in getattr(declared, "items", None) or []}
    if text in items:
        return items[text]
    value = _parse("Enumeration", text)
    if isinstance(value, str) and items:
        raise ValueError(f"'{text}' is not an item of {declared.name} for {variable.name}: use one of "
                         f"{', '.join(items)}")
    return value


def _parse(kind, text):
    """Text as a number or a Boolean; left as text when it is not one (the check then fails)."""
    if kind == "Boolean":
        return {"true": True, "false": False, "1": True, "0": False}.get(text.lower(), text)
    try:
        return int(text) if kind in ("Integer", "Enumeration") else float(text)
    except ValueError:
        return text
