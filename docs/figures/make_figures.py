"""The README's figures, drawn again by the commands that draw them for users, and a record
of what each was drawn from (``figures.json``, which ``tests/test_figures.py`` checks):

    python docs/figures/make_figures.py [FIGURE.png ...]

Each figure is a command's output (runs of shipped scenarios, identifications of their
results), made in a scratch folder and copied here. ``figures.json`` holds per figure the
commands, a hash of its inputs (the scenario files with what they include and read, the
sources of the FMUs they use, the code that draws it, this script) and a hash of the PNG.
A change to any of those inputs makes the figure stale until this script runs again.
"""

import hashlib
import json
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
MANIFEST = HERE / "figures.json"
DRAWING = ["cosim/plotting.py", "cosim/report.py", "docs/figures/make_figures.py"]  # code every figure shares
IDENTIFICATION = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "singletrack" / "identification").glob("*.py"))
#: the design package and the robot's numbers and motor law it is built on
DESIGN = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "singletrack" / "design").glob("*.py")) + [
    "fmus/robot.py", "fmus/nxt_motor.py"]
HANGING = ["run", "identification_hanging", "-o", "hanging"]
GREYBOX = ["identify", "hanging/result.csv", "--model", "greybox", "--input", "motor.U", "--every", "5",
           "--validation", "step/result.csv", "-o", "greybox"]


@dataclass
class Figure:
    """A figure: the ``commands`` (singletrack's, in a scratch folder) that draw ``drawn``
    (a path there), from the shipped ``scenarios``, with ``code`` besides the drawing code."""
    commands: list
    drawn: str
    scenarios: list
    code: list = field(default_factory=list)


FIGURES = {
    "drift.png": Figure([["run", "drift_120s", "-o", "drift"]], "drift/drift.png", ["drift_120s"]),
    "circle_following.png": Figure([["run", "circle_following", "-o", "circle"]], "circle/circle.png",
                                   ["circle_following"]),
    "arx_validation.png": Figure([HANGING, ["identify", "hanging/result.csv", "--model", "arx", "--input", "motor.U",
                                            "--output-column", "gyro.counts", "--every", "10", "-o", "arx"]],
                                 "arx/arx_validation.png", ["identification_hanging"], IDENTIFICATION),
    "greybox_fit.png": Figure([HANGING, ["run", "step_validation", "-o", "step"], GREYBOX], "greybox/greybox_fit.png",
                              ["identification_hanging", "step_validation"], IDENTIFICATION),
    "step_validation.png": Figure([HANGING, ["run", "step_validation", "-o", "step"], GREYBOX],
                                  "greybox/step_validation.png", ["identification_hanging", "step_validation"],
                                  IDENTIFICATION),
    "greybox_resid.png": Figure([HANGING, ["run", "step_validation", "-o", "step"], GREYBOX],
                                "greybox/greybox_resid.png", ["identification_hanging", "step_validation"],
                                IDENTIFICATION),
    "design_pole_zero.png": Figure([["design", "reaction-wheel-motor", "--sample-period", "0.1", "--input-delay",
                                     "0.087", "-o", "design_bluetooth"]], "design_bluetooth/design.png", [],
                                   DESIGN + ["fmus/balance_controller.py"]),
    "roa_phase.png": Figure([["roa", "--thesis", "--portrait", "-o", "roa"]], "roa/roa.png", [],
                            DESIGN + ["fmus/reaction_wheel_body.py", "fmus/state_feedback.py", "fmus/dc_motor.py"]),
}


def inputs_hash(figure: Figure) -> str:
    """A hash of everything ``figure`` is drawn from (see the module's docstring)."""
    from fmus import FMU_NAMES
    from fmus.build import source_hash
    from cosim.scenario import load_scenario
    files, fmus = set(DRAWING) | set(figure.code), set()
    for name in figure.scenarios:
        path = ROOT / "scenarios" / f"{name}.yaml"
        files |= {str(p.relative_to(ROOT)) for p in _read_files(path)}
        fmus |= {spec.fmu for spec in load_scenario(path).components.values() if spec.fmu in FMU_NAMES}
    digest = hashlib.sha256()
    for file in sorted(files):
        digest.update(file.encode() + b"\0" + (ROOT / file).read_bytes())
    for fmu in sorted(fmus):
        digest.update(fmu.encode() + b"\0" + source_hash(fmu).encode())
    return digest.hexdigest()


def _read_files(path: Path) -> set:
    """``path`` and the files it names that exist beside it (includes, tables), and theirs."""
    import yaml
    found, pending = set(), [path]
    while pending:
        path = pending.pop()
        if path in found:
            continue
        found.add(path)
        if path.suffix == ".yaml":
            pending += [path.parent / text for text in _strings(yaml.safe_load(path.read_text()))
                        if text.endswith((".yaml", ".csv")) and (path.parent / text).is_file()]
    return found


def _strings(node):
    if isinstance(node, str):
        yield node
    elif isinstance(node, dict):
        for value in node.values():
            yield from _strings(value)
    elif isinstance(node, list):
        for value in node:
            yield from _strings(value)


def png_hash(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def main(names: list) -> int:
    unknown = [name for name in names if name not in FIGURES]
    if unknown:
        print(f"make_figures: no figure {unknown[0]}; the figures are {', '.join(FIGURES)}", file=sys.stderr)
        return 2
    chosen = {name: FIGURES[name] for name in names or FIGURES}
    manifest = json.loads(MANIFEST.read_text()) if MANIFEST.is_file() else {}
    with tempfile.TemporaryDirectory(prefix="singletrack_figures_") as scratch:
        done = []
        for figure in chosen.values():
            for command in figure.commands:
                if command not in done:
                    print("singletrack", " ".join(command), flush=True)
                    subprocess.run([sys.executable, "-m", "singletrack.cli", "-q", *command], cwd=scratch, check=True)
                    done.append(command)
        for name, figure in chosen.items():
            shutil.copyfile(Path(scratch) / figure.drawn, HERE / name)
            manifest[name] = {"commands": [" ".join(["singletrack", *c]) for c in figure.commands],
                              "inputs_sha256": inputs_hash(figure), "png_sha256": png_hash(HERE / name)}
    MANIFEST.write_text(json.dumps({name: manifest[name] for name in FIGURES if name in manifest}, indent=2) + "\n")
    print(f"written {', '.join(chosen)} and {MANIFEST.name} in {HERE}")
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    sys.exit(main(sys.argv[1:]))
