"""Compile the C test FMU (lowpass.c) with gcc and zip it as LowPass.fmu."""

import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy

HERE = Path(__file__).resolve().parent
HEADERS = Path(fmpy.__file__).parent / "c-code"  # the FMI 2.0 headers fmpy ships


def build_lowpass(out_dir: Path) -> Path:
    compiler = shutil.which("gcc") or shutil.which("cc")
    if compiler is None:
        raise RuntimeError("no C compiler (gcc) on PATH")
    library = out_dir / "lowpass.so"
    subprocess.run([compiler, "-shared", "-fPIC", "-O2", "-Wall", f"-I{HEADERS}", str(HERE / "lowpass.c"),
                    "-o", str(library), "-lm"], check=True, capture_output=True, text=True)
    fmu = out_dir / "LowPass.fmu"
    with zipfile.ZipFile(fmu, "w") as archive:
        archive.write(HERE / "modelDescription.xml", "modelDescription.xml")
        archive.write(library, "binaries/linux64/lowpass.so")
    return fmu
