"""The newest-version check's bookkeeping (.ci/newest): what a fresh install would get today
against constraints.txt, which changed release broke the suite, the lock written from a green
run, and the releases that pyproject.toml's upper bounds keep out.

    python .ci/versions.py newest REPORT             name==version of pip's --dry-run --report
    python .ci/versions.py changes NEWEST            what differs from constraints.txt, a line each
    python .ci/versions.py culprit VENV NEWEST       each changed release put back to the locked
                                                     one alone, the last failed tests rerun
    python .ci/versions.py lock VENV                 constraints.txt from the venv's pip freeze
    python .ci/versions.py beyond                    newer releases outside an upper bound
"""

import json
import re
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LOCK = ROOT / "constraints.txt"
PROJECT = "singletrack"
HEADER = f"""\
# The versions the test suite last passed with, one line a package: the README's test command
# and CI install with `-c constraints.txt`, so that a new release of a dependency cannot turn
# a green main red without a commit. Refreshed on purpose, in a commit of its own, by
# `bash .ci/newest --lock` (the newest releases within pyproject.toml's ranges, the suite and
# the wheel smoke run on them, then pip freeze). The wheel's own dependencies stay ranges.
# Written by .ci/versions.py on Python {sys.version_info.major}.{sys.version_info.minor}.
"""


def canonical(name: str) -> str:
    """PEP 503's normalised name: FMPy, fmu_manipulation_toolbox -> fmpy, fmu-manipulation-toolbox."""
    return re.sub(r"[-_.]+", "-", name).lower()


def pins(lines) -> dict:
    """{canonical name: version} of `name==version` lines; comments and other lines skipped."""
    found = {}
    for line in lines:
        name, equals, version = line.split("#")[0].strip().partition("==")
        if equals:
            found[canonical(name)] = version.strip()
    return found


def newest(report: str) -> None:
    """The releases of pip's install report, as pins (the project itself left out)."""
    for item in json.loads(Path(report).read_text())["install"]:
        name = canonical(item["metadata"]["name"])
        if name != PROJECT:
            print(f"{name}=={item['metadata']['version']}")


def changes(newest_pins: str) -> None:
    locked, found = pins(LOCK.read_text().splitlines()), pins(Path(newest_pins).read_text().splitlines())
    for name in sorted(locked.keys() | found.keys()):
        if locked.get(name) != found.get(name):
            print(f"{name} {locked.get(name, '(not locked)')} -> {found.get(name, '(no longer needed)')}")


def _pip(venv: Path, *args) -> None:
    subprocess.run([venv / "bin" / "pip", "install", "-q", "--no-deps", *args], check=True)


def culprit(venv: str, newest_pins: str) -> int:
    """Put each changed release back to its locked version alone and rerun the failed tests:
    those whose return makes them pass are named. Returns 1 (the check failed either way)."""
    venv = Path(venv)
    locked, found = pins(LOCK.read_text().splitlines()), pins(Path(newest_pins).read_text().splitlines())
    changed = sorted(name for name in found if name in locked and locked[name] != found[name])
    named = []
    for name in changed:
        _pip(venv, f"{name}=={locked[name]}")
        rerun = subprocess.run([venv / "bin" / "python", "-m", "pytest", "-q", "--lf"],
                               cwd=ROOT, capture_output=True, text=True)
        _pip(venv, f"{name}=={found[name]}")
        if rerun.returncode == 0:
            named.append(name)
    if named:
        for name in named:
            print(f"newest-version check: {name} {found[name]} breaks the suite (with {locked[name]}, the "
                  f"locked release, the failed tests pass): fix our code for it, or bound {name} below "
                  f"{found[name]} in pyproject.toml")
    else:
        print(f"newest-version check: the suite fails on the newest releases and no single one of them "
              f"explains it ({', '.join(f'{n} {found[n]}' for n in changed) or 'none changed'}): "
              f"several together, or a package new to the install")
    return 1


def lock(venv: str) -> None:
    frozen = subprocess.run([Path(venv) / "bin" / "pip", "freeze", "--exclude-editable"], check=True,
                            capture_output=True, text=True).stdout.splitlines()
    lines = [f"{name}=={version}" for name, version in sorted(pins(frozen).items()) if name != PROJECT]
    LOCK.write_text(HEADER + "\n".join(lines) + "\n")
    print(f"{LOCK.name}: {len(lines)} pins written")


def beyond() -> None:
    """Each dependency with an upper bound whose newest release lies outside it: the bound
    to try lifting."""
    from packaging.requirements import Requirement
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    requirements = [Requirement(r) for r in project["dependencies"] + sum(project["optional-dependencies"].values(), [])]
    for requirement in requirements:
        if not any(spec.operator in ("<", "<=", "==", "~=") for spec in requirement.specifier):
            continue
        listing = subprocess.run([sys.executable, "-m", "pip", "index", "versions", requirement.name],
                                 capture_output=True, text=True).stdout
        latest = re.match(r"\S+ \((\S+)\)", listing)
        if latest and not requirement.specifier.contains(latest.group(1), prereleases=False):
            print(f"newest-version check: {requirement.name} {latest.group(1)} is out, outside our range "
                  f"{requirement.specifier}: not tested here; lift the bound to try it")


if __name__ == "__main__":
    verb, *arguments = sys.argv[1:]
    status = {"newest": newest, "changes": changes, "culprit": culprit, "lock": lock, "beyond": beyond}[verb](*arguments)
    sys.exit(status or 0)
