"""The scenarios shipped with singletrack: in a source checkout its ``scenarios/`` folder,
in an installed wheel the same files as ``singletrack/scenarios`` (see pyproject.toml)."""

from pathlib import Path

_HERE = Path(__file__).resolve().parent


def shipped_folder() -> Path:
    checkout = _HERE.parent / "scenarios"
    return checkout if (_HERE.parent / "pyproject.toml").is_file() else _HERE / "scenarios"


def scenario_argument(text) -> Path:
    """A scenario named on the command line: a path, or a shipped scenario's name
    (``open_loop_fall`` or ``open_loop_fall.yaml``) when no such file is here."""
    path = Path(text)
    if path.exists() or path.parent != Path("."):
        return path
    shipped = shipped_folder() / (path.name if path.suffix else f"{path.name}.yaml")
    return shipped if shipped.is_file() else path
