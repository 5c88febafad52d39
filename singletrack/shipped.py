"""The scenarios shipped with singletrack: in a source checkout its ``scenarios/`` folder,
in an installed wheel the same files as ``singletrack/scenarios`` (see pyproject.toml)."""

from pathlib import Path

_HERE = Path(__file__).resolve().parent


def shipped_folder() -> Path:
    checkout = _HERE.parent / "scenarios"
    return checkout if (_HERE.parent / "pyproject.toml").is_file() else _HERE / "scenarios"


def scenario_argument(text) -> Path:
    """A scenario named on the command line: a path; else a shipped scenario, by its name
    (``open_loop_fall`` or ``open_loop_fall.yaml``) or its path in the source tree
    (``scenarios/open_loop_fall.yaml``, as the README writes them)."""
    path = Path(text)
    if path.exists():
        return path
    inside = path.relative_to("scenarios") if path.parts[:1] == ("scenarios",) else path
    if inside.parent == Path(".") and not inside.suffix:
        inside = inside.with_suffix(".yaml")
    shipped = shipped_folder() / inside
    return shipped if shipped.is_file() else path
