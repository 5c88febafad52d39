"""What the FMUs offer: their variables as the built modelDescription declares them."""

from dataclasses import dataclass
from pathlib import Path

from fmpy import read_model_description


@dataclass
class VariableRow:
    name: str
    causality: str
    variability: str
    type: str
    unit: str
    start: str
    description: str


def describe(fmu: Path) -> tuple[str, list[VariableRow]]:
    """The FMU's description and one row per variable, in declaration order; an Enumeration
    shows its type, its start item's name and the items this FMU offers."""
    model = read_model_description(fmu)
    return model.description or "", [_row(v) for v in model.modelVariables]


def _row(v) -> VariableRow:
    start = "" if v.start is None else str(v.start)
    if v.type == "Real" and start.endswith(".0"):
        start = start[:-2]  # a whole number as one
    if v.type != "Enumeration" or v.declaredType is None:
        return VariableRow(v.name, v.causality, v.variability, v.type, v.unit or "", start, v.description or "")
    low = int(float(v.min)) if v.min is not None else -2 ** 31
    high = int(float(v.max)) if v.max is not None else 2 ** 31
    items = {int(item.value): item.name for item in v.declaredType.items if low <= int(item.value) <= high}
    listing = ", ".join(f"{value} {name}" for value, name in items.items())
    return VariableRow(v.name, v.causality, v.variability, v.declaredType.name, "",
                       items.get(int(v.start), start) if v.start is not None else "",
                       f"{v.description or ''} ({listing})")


def format_table(name: str, description: str, rows: list[VariableRow]) -> str:
    """A plain-text table of an FMU's variables."""
    header = VariableRow("variable", "causality", "variability", "type", "unit", "start",
                         "description")
    columns = list(VariableRow.__dataclass_fields__)
    table = [header] + rows
    widths = {c: max(len(getattr(r, c)) for r in table) for c in columns[:-1]}
    lines = [f"{name}: {description}"]
    for row in table:
        cells = [getattr(row, c).ljust(widths[c]) for c in columns[:-1]]
        lines.append("  " + "  ".join(cells + [row.description]))
    return "\n".join(lines)


def format_markdown(name: str, description: str, rows: list[VariableRow]) -> str:
    """A Markdown table of an FMU's variables (the README's FMU reference)."""
    lines = [f"### {name}", "", description, "",
             "| variable | causality | type | unit | start | description |",
             "| --- | --- | --- | --- | --- | --- |"]
    for row in rows:
        lines.append(f"| `{row.name}` | {row.causality} | {row.type} | {row.unit} | {row.start} "
                     f"| {row.description} |")
    return "\n".join(lines)
