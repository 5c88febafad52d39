"""Compile the C test FMUs of this folder with gcc and zip them as FMUs.

`build_fmu(name, out_dir)` compiles `name.c` against the FMI headers fmpy ships and zips it with
its model description (`name.xml`; `modelDescription.xml` for lowpass) as `<modelName>.fmu`.
The FMI version, modelName and modelIdentifier are read from the description, so the archive
layout follows it: binaries/linux64/<modelIdentifier>.so for FMI 2.0,
binaries/x86_64-linux/<modelIdentifier>.so for FMI 3.0."""

import shutil
import subprocess
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import fmpy

HERE = Path(__file__).resolve().parent
HEADERS = Path(fmpy.__file__).parent / "c-code"  # the FMI 2.0 and 3.0 headers fmpy ships

DESCRIPTIONS = {"lowpass": "modelDescription.xml"}  # the first FMU keeps the standard's file name
PLATFORMS = {"2.0": "linux64", "3.0": "x86_64-linux"}


def build_fmu(name: str, out_dir: Path) -> Path:
    out_dir = Path(out_dir)
    source = HERE / f"{name}.c"
    description = HERE / DESCRIPTIONS.get(name, f"{name}.xml")
    if not source.is_file() or not description.is_file():
        raise FileNotFoundError(f"no test FMU {name!r}: need {source.name} and {description.name} in {HERE}")
    root = ET.parse(description).getroot()
    version = root.get("fmiVersion")
    if version not in PLATFORMS:
        raise ValueError(f"{description.name}: unsupported fmiVersion {version!r}")
    identifier = root.find("CoSimulation").get("modelIdentifier")

    compiler = shutil.which("gcc") or shutil.which("cc")
    if compiler is None:
        raise RuntimeError("no C compiler (gcc) on PATH")
    library = out_dir / f"{identifier}.so"
    # FMI 3.0: FMI3_FUNCTION_PREFIX stays undefined, so the functions keep their plain names
    compiled = subprocess.run([compiler, "-shared", "-fPIC", "-O2", "-Wall", f"-I{HEADERS}", str(source),
                               "-o", str(library), "-lm"], capture_output=True, text=True)
    if compiled.returncode != 0:
        raise RuntimeError(f"compiling {source.name} failed:\n{compiled.stderr}")

    fmu = out_dir / f"{root.get('modelName')}.fmu"
    with zipfile.ZipFile(fmu, "w") as archive:
        archive.write(description, "modelDescription.xml")
        archive.write(library, f"binaries/{PLATFORMS[version]}/{identifier}.so")
    return fmu


def build_lowpass(out_dir: Path) -> Path:
    return build_fmu("lowpass", out_dir)
