"""SSP 1.0 exchange: a scenario written as a System Structure Package, and a package read
back as a scenario.

The package holds ``SystemStructure.ssd`` (the components with their typed connectors:
every output and the connected inputs,
the connections with their linear transformations, the default experiment),
``resources/<component>.fmu`` and ``resources/<component>.ssv`` (the component's parameters
and start values, bound to it; every set is named ``initial``, the name other tools, e.g.
ecos, are told to initialise with). What SSP 1.0 cannot say (the communication step, the
algorithm, step multiples, signals, events, what to record and plot) travels in an
annotation of type ``org.singletrack.scenario`` that other tools ignore.
"""

import hashlib
import re
import shutil
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import yaml

from .errors import UserError
from .fmi_types import fmi_type, kind_of
from .scenario import ScenarioError, load_scenario
from .system import build_system, unit_of

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
ANNOTATION = "org.singletrack.scenario"
ST = "https://singletrack.invalid/ssp"
for prefix, uri in (("ssd", SSD), ("ssc", SSC), ("ssv", SSV), ("st", ST)):
    ET.register_namespace(prefix, uri)



def export_ssp(scenario_path, target: Path) -> Path:
    """Write the scenario (checked against its FMUs first) as an SSP 1.0 package."""
    scenario = load_scenario(scenario_path)
    system = build_system(scenario)
    root = ET.Element(f"{{{SSD}}}SystemStructureDescription", {"version": "1.0", "name": scenario.path.stem})
    top = ET.SubElement(root, f"{{{SSD}}}System", {"name": scenario.path.stem,
                                                    "description": scenario.description or scenario.path.stem})
    elements = ET.SubElement(top, f"{{{SSD}}}Elements")
    units = set()
    connected = {c.target for c in system.connections}
    for name, component in system.components.items():
        element = ET.SubElement(elements, f"{{{SSD}}}Component", {
            "name": name, "type": "application/x-fmu-sharedlibrary", "source": f"resources/{name}.fmu"})
        connectors = ET.SubElement(element, f"{{{SSD}}}Connectors")
        for variable in component.model.modelVariables:  # unconnected inputs keep their start value
            if variable.causality != "output" and (name, variable.name) not in connected:
                continue
            connector = ET.SubElement(connectors, f"{{{SSD}}}Connector",
                                      {"name": variable.name, "kind": variable.causality})
            unit = unit_of(variable)
            typed = ET.SubElement(connector, f"{{{SSC}}}{fmi_type(variable.type).ssp}")
            if unit and kind_of(variable) == "Real":
                typed.set("unit", unit)
                units.add(unit)
        if component.start_values:
            bindings = ET.SubElement(element, f"{{{SSD}}}ParameterBindings")
            ET.SubElement(bindings, f"{{{SSD}}}ParameterBinding", {"type": "application/x-ssp-parameter-set",
                                                                  "source": f"resources/{name}.ssv"})
    if system.connections:
        connections = ET.SubElement(top, f"{{{SSD}}}Connections")
        for c in system.connections:
            connection = ET.SubElement(connections, f"{{{SSD}}}Connection", {
                "startElement": c.source[0], "startConnector": c.source[1],
                "endElement": c.target[0], "endConnector": c.target[1]})
            if c.gain != 1.0 or c.offset != 0.0:
                ET.SubElement(connection, f"{{{SSC}}}LinearTransformation",
                              {"factor": repr(c.gain), "offset": repr(c.offset)})
    _units(root, system, units)
    experiment = ET.SubElement(root, f"{{{SSD}}}DefaultExperiment",
                               {"startTime": repr(scenario.start), "stopTime": repr(scenario.stop)})
    annotations = ET.SubElement(experiment, f"{{{SSD}}}Annotations")
    annotation = ET.SubElement(annotations, f"{{{SSC}}}Annotation", {"type": ANNOTATION})
    ET.SubElement(annotation, f"{{{ST}}}Scenario").text = yaml.safe_dump(_rest_of(scenario))
    target = Path(target)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as archive:
            archive.writestr("SystemStructure.ssd", ET.tostring(root, xml_declaration=True, encoding="UTF-8"))
            for name, component in system.components.items():
                archive.write(component.path, f"resources/{name}.fmu")
                if component.start_values:
                    archive.writestr(f"resources/{name}.ssv", _parameter_set(component))
    except OSError as error:
        raise UserError(f"cannot write {target}: {error.strerror}; pick a folder you can write to") from None
    return target


def _units(root, system, names):
    definitions = {}
    for component in system.components.values():
        for unit in component.model.unitDefinitions:
            definitions.setdefault(unit.name, unit)
    known = [definitions[name] for name in sorted(names) if name in definitions and definitions[name].baseUnit]
    if not known:
        return
    units = ET.Element(f"{{{SSD}}}Units")
    for unit in known:
        element = ET.SubElement(units, f"{{{SSC}}}Unit", {"name": unit.name})
        base = unit.baseUnit
        ET.SubElement(element, f"{{{SSC}}}BaseUnit",
                      {k: str(int(getattr(base, k))) for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
                       if getattr(base, k)})
    root.append(units)


def _parameter_set(component) -> bytes:
    """One component's parameters and start values, named relative to it."""
    root = ET.Element(f"{{{SSV}}}ParameterSet", {"version": "1.0", "name": "initial"})
    parameters = ET.SubElement(root, f"{{{SSV}}}Parameters")
    for variable, value in component.start_values.items():
        kind = kind_of(component.variables[variable])
        parameter = ET.SubElement(parameters, f"{{{SSV}}}Parameter", {"name": variable})
        tag = fmi_type(component.variables[variable].type).ssp
        text = str(value).lower() if kind == "Boolean" else repr(value)
        ET.SubElement(parameter, f"{{{SSV}}}{tag}", {"value": text})
    return ET.tostring(root, xml_declaration=True, encoding="UTF-8")


def _rest_of(scenario) -> dict:
    """The scenario's parts SSP 1.0 has no place for."""
    document = scenario.document
    rest = {"step": scenario.step, "algorithm": scenario.algorithm,
            "step_multiples": {n: c.step_multiple for n, c in scenario.components.items() if c.step_multiple != 1}}
    for key in ("inputs", "events", "record", "plots", "description"):
        if key in document:
            rest[key] = document[key]
    return rest


def import_ssp(path: Path, folder: Path | None = None) -> dict:
    """Unpack an .ssp into ``folder`` (default: a hidden folder beside it, named by its
    content's hash) and return it as a scenario mapping (its FMUs in that folder)."""
    path = Path(path)
    try:
        archive = zipfile.ZipFile(path)
    except (OSError, zipfile.BadZipFile) as error:
        raise ScenarioError(f"{path}: not an SSP package (a zip with SystemStructure.ssd): {error}") from None
    folder = Path(folder) if folder else unpacked_folder(path)
    with archive:
        if "SystemStructure.ssd" not in archive.namelist():
            raise ScenarioError(f"{path}: no SystemStructure.ssd in the package")
        shutil.rmtree(folder, ignore_errors=True)
        archive.extractall(folder)
    _check_schema(folder / "SystemStructure.ssd", path)
    return _scenario_from_ssd(folder / "SystemStructure.ssd", folder, _name(path))


def _name(path: Path) -> str:
    """A scenario name from a package's file name (the schema's characters only)."""
    return re.sub(r"[^A-Za-z0-9_.-]", "_", path.stem) or "package"


def unpacked_folder(path: Path) -> Path:
    """Where a package is unpacked by default: a hidden folder beside it, named by its content."""
    try:
        digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    except OSError as error:
        raise ScenarioError(f"{path}: cannot read the package: {error.strerror}") from None
    return path.parent / f".{path.stem}.ssp-{digest}"


def _check_schema(ssd: Path, package: Path):
    from fmpy.ssp.ssd import read_ssd
    try:
        read_ssd(str(package), validate=True)
    except Exception as error:  # noqa: BLE001 (lxml raises several kinds)
        raise ScenarioError(f"{package}: {_schema_problem(str(error))}") from None


def _schema_problem(message: str) -> str:
    """fmpy's validation message in one line, naming the file at fault: fmpy names the .ssd
    when an .ssv it reads is wrong, and puts the reason on the lines after."""
    lines = [line.strip() for line in message.splitlines() if line.strip()]
    reasons = [line for line in lines if not line.startswith("Failed to validate")] or lines[:1]
    text = "; ".join(reasons)
    for namespace, prefix in ((SSD, "ssd"), (SSC, "ssc"), (SSV, "ssv")):
        text = text.replace("{" + namespace + "}", prefix + ":")
    named = re.search(r"\((\S+\.ss[dvm]), line \d+\)", text)
    if named:
        return f"{named[1]} is not well-formed XML: {text}"
    where = "a parameter file (.ssv)" if "ssv:" in text else "SystemStructure.ssd"
    return f"{where} does not follow the SSP 1.0 schema: {text}"


def _scenario_from_ssd(ssd: Path, folder: Path, name: str) -> dict:
    """The system of ``ssd`` as a scenario mapping named ``name``; paths are relative to ``folder``."""
    ns = {"ssd": SSD, "ssc": SSC, "ssv": SSV, "st": ST}
    root = ET.parse(ssd).getroot()
    system = root.find("ssd:System", ns)
    components, connections = {}, []
    for element in system.findall("ssd:Elements/ssd:Component", ns):
        source = element.get("source")
        components[element.get("name")] = {"fmu": str((folder / source).resolve())}
    for element in system.findall("ssd:Elements/ssd:Component", ns):
        for binding in element.findall("ssd:ParameterBindings/ssd:ParameterBinding", ns):
            if binding.get("source"):
                _apply_parameters(folder / binding.get("source"), components, element.get("name"))
    for binding in system.findall("ssd:ParameterBindings/ssd:ParameterBinding", ns):
        if binding.get("source"):
            _apply_parameters(folder / binding.get("source"), components)
    for c in system.findall("ssd:Connections/ssd:Connection", ns):
        link = {"from": f"{c.get('startElement')}.{c.get('startConnector')}",
                "to": f"{c.get('endElement')}.{c.get('endConnector')}"}
        transform = c.find("ssc:LinearTransformation", ns)
        if transform is not None:
            link["gain"] = float(transform.get("factor", 1.0))
            link["offset"] = float(transform.get("offset", 0.0))
        connections.append(link)
    experiment = root.find("ssd:DefaultExperiment", ns)
    start = float(experiment.get("startTime", 0.0)) if experiment is not None else 0.0
    stop = float(experiment.get("stopTime", 1.0)) if experiment is not None else 1.0
    rest = {}
    for annotation in root.iterfind(".//ssc:Annotation", ns):
        if annotation.get("type") == ANNOTATION:
            rest = yaml.safe_load(annotation.find("st:Scenario", ns).text or "{}") or {}
    for name, multiple in rest.pop("step_multiples", {}).items():
        components[name]["step_multiple"] = multiple
    return {"name": name, "description": rest.pop("description", f"SSP package {folder.name}"), "components": components,
            "connections": connections,
            "experiment": {"start": start, "stop": stop, "step": rest.pop("step", (stop - start) / 1000)},
            "algorithm": rest.pop("algorithm", "jacobi"), **rest}


def _apply_parameters(ssv: Path, components: dict, owner: str | None = None):
    """Parameters and start values from an .ssv, sorted into each component's sections; names
    are relative to ``owner`` (a component's binding) or ``component.variable`` (the system's)."""
    from fmpy import read_model_description
    ns = {"ssv": SSV}
    parameter_names = {}
    for parameter in ET.parse(ssv).getroot().findall("ssv:Parameters/ssv:Parameter", ns):
        if owner:
            component, variable = owner, parameter.get("name")
        else:
            component, _, variable = parameter.get("name").partition(".")
        if component not in components:
            raise ScenarioError(f"{ssv}: parameter {parameter.get('name')} names no component of the system")
        value_element = parameter[0]
        kind, text = value_element.tag.split("}")[1], value_element.get("value")
        value = {"Real": float, "Integer": int, "Boolean": lambda v: v.lower() == "true"}[kind](text)
        if component not in parameter_names:
            model = read_model_description(components[component]["fmu"])
            parameter_names[component] = {v.name for v in model.modelVariables if v.causality == "parameter"}
        section = "parameters" if variable in parameter_names[component] else "start"
        components[component].setdefault(section, {})[variable] = value


def scenario_source(path, unpack_to: Path) -> tuple:
    """What to load for ``path`` and the folder its relative paths start from: the path itself
    (None: its own folder), or an SSP package's system as a mapping and the folder it is
    unpacked to (an ``.ssp`` into ``unpack_to``, an ``.ssd`` where it lies)."""
    path = Path(path)
    if path.suffix == ".ssp":
        return import_ssp(path, unpack_to), unpack_to
    if path.suffix == ".ssd":
        if not path.is_file():
            raise ScenarioError(f"{path}: no such file")
        return _scenario_from_ssd(path, path.parent, _name(path)), path.parent
    return path, None
