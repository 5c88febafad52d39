"""SSP 1.0 exchange: a scenario written as a System Structure Package, and a package read
back as a scenario.

The package holds ``SystemStructure.ssd`` (the components with their typed connectors:
every numeric output and the connected inputs, an Enumeration's type defined in the SSD;
the definitions of their units, factor and offset included; the connections with their
linear transformations, which are the whole conversion: where the units differ, the SSD
suppresses a tool's own; the default experiment), ``resources/<component>.fmu`` and
``resources/<component>.ssv`` (the component's parameters and start values, bound to it;
every set is named ``initial``, the name other tools, e.g. ecos, are told to initialise
with; the start values of our FMUs' outputs and Enumerations go into the FMU's copy
instead). With an inputs builder, the scenario's signals and its events on inputs play from
one more component (:func:`as_played`). What SSP 1.0 cannot say (the communication step,
the algorithm, other step multiples and events, what to record and plot) travels in an
annotation of type ``org.singletrack.scenario`` that other tools ignore; the tables signals
read without a builder travel under ``resources/inputs/``. A connection between types (an
Integer output into a Real input) is
refused: SSP leaves it to each tool, and ecos refuses it. String outputs are no connectors:
they cannot be connected, and fmpy's SSP simulator cannot read them.

A package read back applies its parameter sets (files or inline), joins connections through
the system's own connectors, and converts units as SSP says (unless suppressed) where the
FMUs define them.
"""

import copy
import hashlib
import math
import os
import re
import shutil
import tempfile
import warnings
import zipfile
from pathlib import Path
from types import SimpleNamespace
from xml.etree import ElementTree as ET

import yaml

from .errors import UserError
from .fmi_types import NUMERIC, kind_of, typed
from .scenario import ScenarioError, load_scenario
from .signals import shape as signal_shape
from .manipulators import EVENT_SLACK
from .system import EXPONENTS, _a, build_system, unit_conversion, unit_of

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
ANNOTATION = "org.singletrack.scenario"
ST = "https://singletrack.invalid/ssp"
NS = {"ssd": SSD, "ssc": SSC, "ssv": SSV, "st": ST}
for prefix, uri in NS.items():
    ET.register_namespace(prefix, uri)


def export_ssp(scenario_path, target: Path, inputs_builder=None) -> Path:
    """Write the scenario (checked against its FMUs first) as an SSP 1.0 package, through a
    temporary file beside ``target``: a failed export leaves what was there.

    With ``inputs_builder(program, path)``, which builds an FMU playing a program of
    :mod:`cosim.waveforms` shapes (singletrack's :func:`fmus.build.build_scenario_source`),
    the package carries the whole experiment in the standard (:func:`as_played`). What it
    still cannot say is named in one warning."""
    scenario = load_scenario(scenario_path)
    target = Path(target)
    with tempfile.TemporaryDirectory(prefix="singletrack_export_") as scratch:
        if inputs_builder is not None:
            scenario, left = as_played(scenario, lambda program: inputs_builder(program, Path(scratch) / f"{INPUTS}.fmu"))
        else:
            left = [f"its {what} (in our annotation only)" for what, present in
                    (("signals", scenario.inputs), ("events", scenario.events)) if present]
        system = build_system(scenario)
        _check_types(scenario, system)
        if left:
            warnings.warn(f"{target.name}: other tools will not see: {'; '.join(left)}", UserWarning, stacklevel=2)
        _write_package(scenario, system, target)
    return target


#: The component of a package that plays the scenario's signals and events (see :func:`as_played`).
INPUTS = "scenario_inputs"


def as_played(scenario, build_inputs) -> tuple:
    """The scenario as other tools can run it, and what that still leaves out (a list of
    phrases). Its signals, and its events on inputs, become the outputs of one component,
    ``scenario_inputs``, last in the order, connected to the inputs they drove: the FMU that
    ``build_inputs(program)`` returns plays them (:mod:`cosim.waveforms`). A component that
    samples itself at its step multiple (a ``sample_period`` parameter of that length) loses
    the multiple, which changes nothing. Left out: events on parameters, other step
    multiples, a Gauss-Seidel order (other tools choose theirs), fail_if conditions."""
    system = build_system(scenario)
    document = copy.deepcopy(dict(scenario.document))
    document["name"] = scenario.name
    outputs, connections, left = [], [], []
    for spec in scenario.inputs:
        outputs.append(_played_output(system, spec.target, "signal", signal_shape(spec, scenario.folder), outputs))
        connections.append(f"{INPUTS}.{outputs[-1]['name']} -> {'.'.join(spec.target)}")
    document.pop("inputs", None)
    on_parameters = []
    for target, changes in _event_changes(system).items():
        component = system.components[target[0]]
        variable = component.variables[target[1]]
        if variable.causality != "input" or kind_of(variable) not in ("Real", "Integer", "Boolean"):
            on_parameters += [{"time": t, "set": {".".join(target): value}} for t, value in changes]
            continue
        shape = {"signal": "events", "start": _start_of(component, variable, scenario),
                 "times": [t for t, _ in changes], "values": [value for _, value in changes],
                 "slack": EVENT_SLACK * scenario.step}
        outputs.append(_played_output(system, target, "events", shape, outputs))
        connections.append(f"{INPUTS}.{outputs[-1]['name']} -> {'.'.join(target)}")
    document["events"] = on_parameters
    if on_parameters:
        left.append("events on " + ", ".join(sorted({k for e in on_parameters for k in e["set"]})))
    for name, spec in document["components"].items():
        multiple = spec.get("step_multiple", 1)
        if multiple != 1 and _samples_itself(system.components[name], multiple * scenario.step):
            spec.pop("step_multiple")
        elif multiple != 1:
            left.append(f"step_multiple {multiple} of {name}")
    if outputs:
        if INPUTS in document["components"]:
            raise ScenarioError(f"{scenario.origin}: a component is named {INPUTS}, the name the package gives "
                                f"the scenario's inputs; rename it to export")
        document["components"][INPUTS] = {"fmu": str(build_inputs({"outputs": outputs}))}
        document["connections"] = list(document.get("connections", [])) + connections
    if scenario.algorithm != "jacobi":
        left.append(f"the {scenario.algorithm} order (other tools choose their own)")
    if scenario.fail_if:
        left.append("fail_if conditions")
    return load_scenario(document, folder=scenario.folder), left


def _start_of(component, variable, scenario):
    """The value an input has before its first event: the scenario's, else the FMU's."""
    if variable.name in component.start_values:
        return component.start_values[variable.name]
    try:
        return typed(variable, variable.start, text=True) if variable.start is not None else 0
    except ValueError as error:
        raise ScenarioError(f"{scenario.origin}: {component.name}.{variable.name}: the FMU's own start value: "
                            f"{error}; give one under start") from None


def _event_changes(system) -> dict:
    """Per (component, variable): the (time, value) pairs the events set, in time order."""
    changes = {}
    for time, values in system.events:
        for target, value in values.items():
            changes.setdefault(target, []).append((time, value))
    return changes


def _played_output(system, target, what: str, shape: dict, outputs: list) -> dict:
    """An output of the ScenarioSource program (besides ``outputs``), driving ``target`` with ``shape``."""
    component = system.components[target[0]]
    variable = component.variables[target[1]]
    output = {"name": _output_name(target, outputs), "kind": kind_of(variable) if what == "events" else "Real",
              "description": f"drives {'.'.join(target)}: the scenario's {what}", "shape": shape}
    base = _unit_definition(component, variable)
    if base is not None and output["kind"] == "Real":
        output["unit"] = unit_of(variable)
        output["base_unit"] = {k: getattr(base, k) for k in EXPONENTS + ("factor", "offset")
                               if getattr(base, k) != (1.0 if k == "factor" else 0)}
    return output


def _output_name(target, outputs: list) -> str:
    """The name of the ScenarioSource output driving ``target``: ``component_variable`` in
    identifier characters, numbered where it would take the name of one of ``outputs``."""
    name, taken = re.sub(r"\W", "_", "_".join(target)), {output["name"] for output in outputs}
    return name if name not in taken else next(f"{name}_{n}" for n in range(2, len(outputs) + 3)
                                               if f"{name}_{n}" not in taken)


def _samples_itself(component, period: float) -> bool:
    """Whether the component, one of ours, samples at ``period`` by its own ``sample_period``."""
    variable = component.variables.get("sample_period")
    if not component.honours_declared_starts or variable is None or variable.causality != "parameter":
        return False
    value = component.start_values.get("sample_period", float(variable.start or 0.0))
    return abs(value - period) <= 1e-9 * period


def _write_package(scenario, system, target: Path):
    """The package of ``system`` at ``target``, through a temporary file beside it."""
    rest, tables = _rest_of(scenario)
    root = _description(scenario, system, rest)
    partial = target.with_name(f".{target.name}.{os.getpid()}.part")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
            archive.writestr("SystemStructure.ssd", _xml(root))
            for name, component in system.components.items():
                in_fmu, in_set = _start_values_split(component)
                if in_fmu:
                    archive.writestr(f"resources/{name}.fmu", _fmu_starting_at(component.path, in_fmu))
                else:
                    archive.write(component.path, f"resources/{name}.fmu")
                if in_set:
                    archive.writestr(f"resources/{name}.ssv", _parameter_set(component, in_set))
            for name, table in tables.items():
                archive.write(table, name)
        os.replace(partial, target)
    except OSError as error:
        raise UserError(f"cannot write {target}: {error.strerror}; pick a folder you can write to") from None
    finally:
        partial.unlink(missing_ok=True)


def _check_types(scenario, system):
    """Every connection joins connectors of one type: SSP leaves a conversion to each tool."""
    for spec, c in zip(scenario.connections, system.connections):
        kinds = [kind_of(system.components[n].variables[v]) for n, v in (c.source, c.target)]
        if kinds[0] != kinds[1]:
            text = f"{'.'.join(c.source)} -> {'.'.join(c.target)}"
            raise ScenarioError(f"{spec.where}: {text}: {_a(kinds[0])} output into {_a(kinds[1])} input cannot go "
                                f"into an SSP package (SSP leaves conversions between types to each tool, and "
                                f"ecos refuses them); connect an output and an input of one type to export it")


def _description(scenario, system, rest: dict) -> ET.Element:
    """The SystemStructure.ssd of ``system``, with ``rest`` in our annotation."""
    root = ET.Element(f"{{{SSD}}}SystemStructureDescription", {"version": "1.0", "name": scenario.name})
    top = ET.SubElement(root, f"{{{SSD}}}System", {"name": scenario.name,
                                                    "description": scenario.description or scenario.name})
    elements = ET.SubElement(top, f"{{{SSD}}}Elements")
    units, enumerations = {}, {}
    connected = {c.target for c in system.connections}
    for name, component in system.components.items():
        element = ET.SubElement(elements, f"{{{SSD}}}Component", {
            "name": name, "type": "application/x-fmu-sharedlibrary", "source": f"resources/{name}.fmu"})
        connectors = ET.SubElement(element, f"{{{SSD}}}Connectors")
        for variable in component.model.modelVariables:  # unconnected inputs keep their start value
            kind = kind_of(variable)
            if (variable.causality != "output" or kind not in NUMERIC) and (name, variable.name) not in connected:
                continue
            connector = ET.SubElement(connectors, f"{{{SSD}}}Connector",
                                      {"name": variable.name, "kind": variable.causality})
            typed = ET.SubElement(connector, f"{{{SSC}}}{kind}")
            if kind == "Real" and _unit_definition(component, variable):
                typed.set("unit", unit_of(variable))
                units.setdefault(unit_of(variable), _unit_definition(component, variable))
            if kind == "Enumeration":
                typed.set("name", _enumeration_name(enumerations, name, variable.declaredType))
        if _start_values_split(component)[1]:
            bindings = ET.SubElement(element, f"{{{SSD}}}ParameterBindings")
            ET.SubElement(bindings, f"{{{SSD}}}ParameterBinding", {"type": "application/x-ssp-parameter-set",
                                                                  "source": f"resources/{name}.ssv"})
    if system.connections:
        connections = ET.SubElement(top, f"{{{SSD}}}Connections")
        for c in system.connections:
            connection = ET.SubElement(connections, f"{{{SSD}}}Connection", {
                "startElement": c.source[0], "startConnector": c.source[1],
                "endElement": c.target[0], "endConnector": c.target[1]})
            if system.unit(*c.source) != system.unit(*c.target) and c.target_type == "Real":
                connection.set("suppressUnitConversion", "true")  # the transformation is the conversion
            if c.gain != 1.0 or c.offset != 0.0:
                ET.SubElement(connection, f"{{{SSC}}}LinearTransformation",
                              {"factor": _real(c.gain), "offset": _real(c.offset)})
    if enumerations:
        definitions = ET.SubElement(root, f"{{{SSD}}}Enumerations")
        for name, declared in enumerations.items():
            enumeration = ET.SubElement(definitions, f"{{{SSC}}}Enumeration", {"name": name})
            for item in declared.items:
                ET.SubElement(enumeration, f"{{{SSC}}}Item", {"name": item.name, "value": str(int(item.value))})
    if units:
        definitions = ET.SubElement(root, f"{{{SSD}}}Units")
        for name, base in sorted(units.items()):
            attributes = {k: str(int(getattr(base, k))) for k in EXPONENTS if getattr(base, k)}
            attributes.update({k: _real(getattr(base, k)) for k, plain in (("factor", 1.0), ("offset", 0.0))
                               if getattr(base, k) != plain})
            ET.SubElement(ET.SubElement(definitions, f"{{{SSC}}}Unit", {"name": name}), f"{{{SSC}}}BaseUnit",
                          attributes)
    experiment = ET.SubElement(root, f"{{{SSD}}}DefaultExperiment",
                               {"startTime": _real(scenario.start), "stopTime": _real(scenario.stop)})
    annotations = ET.SubElement(experiment, f"{{{SSD}}}Annotations")
    annotation = ET.SubElement(annotations, f"{{{SSC}}}Annotation", {"type": ANNOTATION})
    ET.SubElement(annotation, f"{{{ST}}}Scenario").text = yaml.safe_dump(rest)
    return root


def _unit_definition(component, variable):
    """The base unit the variable's FMU defines its unit by (None: no unit, or no definition)."""
    name = unit_of(variable)
    return next((u.baseUnit for u in component.model.unitDefinitions if u.name == name), None) if name else None


def _enumeration_name(enumerations: dict, component: str, declared) -> str:
    """The SSD's name of an FMU's Enumeration type: its own, or the component's and its own when
    another FMU's type of that name has other items."""
    items = [(item.name, int(item.value)) for item in declared.items]
    for name in (declared.name, f"{component}.{declared.name}"):
        known = enumerations.get(name)
        if known is None or [(item.name, int(item.value)) for item in known.items] == items:
            enumerations[name] = declared
            return name


def _real(value: float) -> str:
    """A float as XML Schema writes a double."""
    return "NaN" if math.isnan(value) else ("INF" if value > 0 else "-INF") if math.isinf(value) else repr(value)


def _start_values_split(component) -> tuple:
    """A component's start values as (those the package writes into its copy of the FMU's
    modelDescription, those its parameter set carries). In the FMU, if it starts from its
    modelDescription (ours do): outputs' (libcosim takes parameter sets for parameters and
    inputs only) and Enumerations' (ecos has no Enumeration variables, and refuses an
    ``ssv:Enumeration``)."""
    in_fmu = {name: value for name, value in component.start_values.items() if component.honours_declared_starts
              and (component.variables[name].causality == "output" or kind_of(component.variables[name]) == "Enumeration")}
    return in_fmu, {name: value for name, value in component.start_values.items() if name not in in_fmu}


def _fmu_starting_at(path: Path, values: dict) -> bytes:
    """The FMU at ``path`` with ``values`` as its variables' start values in its modelDescription."""
    import io
    buffer = io.BytesIO()
    with zipfile.ZipFile(path) as source, zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as copy_:
        for entry in source.infolist():
            data = source.read(entry)
            if entry.filename == "modelDescription.xml":
                root = ET.fromstring(data)
                for element in root.find("ModelVariables"):
                    if element.get("name") in values:  # FMI 3.0: the variable; FMI 2.0: its typed child
                        typed_element = element if element.tag != "ScalarVariable" else element[0]
                        value = values[element.get("name")]
                        typed_element.set("start", str(value).lower() if isinstance(value, bool) else
                                          _real(value) if isinstance(value, float) else str(value))
                data = ET.tostring(root, xml_declaration=True, encoding="UTF-8")
            copy_.writestr(entry, data)
    return buffer.getvalue()


def _parameter_set(component, values: dict) -> bytes:
    """Start values of one component, named relative to it (an Enumeration's by its item's name)."""
    root = ET.Element(f"{{{SSV}}}ParameterSet", {"version": "1.0", "name": "initial"})
    parameters = ET.SubElement(root, f"{{{SSV}}}Parameters")
    for name, value in values.items():
        variable = component.variables[name]
        kind = kind_of(variable)
        if kind == "Enumeration":
            value = next(item.name for item in variable.declaredType.items if int(item.value) == value)
        text = {"Real": _real, "Boolean": lambda v: str(v).lower()}.get(kind, str)(value)
        ET.SubElement(ET.SubElement(parameters, f"{{{SSV}}}Parameter", {"name": name}), f"{{{SSV}}}{kind}",
                      {"value": text})
    return _xml(root)


def _xml(root) -> bytes:
    """A document's bytes, indented: a schema complaint's line then points at one element."""
    ET.indent(root)
    return ET.tostring(root, xml_declaration=True, encoding="UTF-8")


def _rest_of(scenario) -> tuple:
    """The scenario's parts SSP 1.0 has no place for, and the tables its signals read (name in
    the package -> file), which travel under ``resources/inputs/``."""
    document = scenario.document
    rest = {"step": scenario.step, "algorithm": scenario.algorithm,
            "step_multiples": {n: c.step_multiple for n, c in scenario.components.items() if c.step_multiple != 1}}
    for key in ("inputs", "events", "record", "plots", "description"):
        if key in document:
            rest[key] = copy.deepcopy(document[key])
    tables = {}
    for target, options in rest.get("inputs", {}).items():
        if "file" in options:
            name = f"resources/inputs/{target}{Path(options['file']).suffix}"
            tables[name], options["file"] = scenario.folder / options["file"], name
    return rest, tables


def import_ssp(path: Path, folder: Path | None = None) -> dict:
    """Unpack an .ssp into ``folder`` and return it as a scenario mapping (its FMUs in that
    folder). Without ``folder``, into :func:`unpacked_folder` (in the system's temporary
    folder, never beside the package), which the caller removes when done. Nothing is
    written beside the package."""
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
    return _scenario_from_ssd(folder / "SystemStructure.ssd", folder, _name(path), path)


def _name(path: Path) -> str:
    """A scenario name from a package's file name (the schema's characters only)."""
    return re.sub(r"[^A-Za-z0-9_.-]", "_", path.stem) or "package"


def unpacked_folder(path: Path) -> Path:
    """Where :func:`import_ssp` unpacks a package given no folder: a folder in the system's
    temporary folder named by the package's content (remove it with ``shutil.rmtree``)."""
    try:
        digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    except OSError as error:
        raise ScenarioError(f"{path}: cannot read the package: {error.strerror}") from None
    return Path(tempfile.gettempdir()) / f"singletrack-{_name(path)}.ssp-{digest}"


def _check_schema(ssd: Path, origin: Path):
    """``ssd`` and the parameter files it binds against the SSP 1.0 schema fmpy ships (what
    fmpy's read_ssd checks, for a package only); problems name ``origin``."""
    from fmpy.ssp.ssd import read_ssv, validate_tree
    from lxml import etree
    where = ssd.name
    try:
        root = etree.parse(str(ssd)).getroot()
        validate_tree(root, "SystemStructureDescription.xsd")
        sources = [binding.get("source") for binding in root.iterfind(f".//{{{SSD}}}ParameterBinding[@source]")]
        for source in sources:
            if (ssd.parent / source).is_file():
                where = source
                read_ssv(str(ssd.parent / source), validate=True)
    except Exception as error:  # noqa: BLE001 (lxml raises several kinds)
        raise ScenarioError(f"{origin}: {_schema_problem(error, where, ssd.parent)}") from None
    missing = [source for source in sources if not (ssd.parent / source).is_file()]
    if missing:
        raise ScenarioError(f"{origin}: no parameter file {missing[0]}, which a ParameterBinding names (relative "
                            f"to {ssd.name}); add it or remove the binding")


def _schema_problem(error: Exception, where: str, folder: Path) -> str:
    """lxml's or fmpy's complaint about the file ``where`` in one line: fmpy puts the reasons
    on the lines after its first (which names the .ssd whatever it read), lxml names files by
    their path in ``folder``."""
    from lxml import etree
    lines = [line.strip() for line in str(error).replace(f"{folder}{os.sep}", "").splitlines() if line.strip()]
    text = "; ".join([line for line in lines if not line.startswith("Failed to validate")] or lines[:1])
    for namespace, prefix in ((SSD, "ssd"), (SSC, "ssc"), (SSV, "ssv")):
        text = text.replace("{" + namespace + "}", prefix + ":")
    fault = "is not well-formed XML" if isinstance(error, etree.XMLSyntaxError) else \
        "does not follow the SSP 1.0 schema"
    return f"{where} {fault}: {text}"


def _scenario_from_ssd(ssd: Path, folder: Path, name: str, origin: Path) -> dict:
    """The system of ``ssd`` as a scenario mapping named ``name``; paths are relative to
    ``folder``; messages name ``origin`` (the package, or the bare .ssd)."""
    root = ET.parse(ssd).getroot()
    system = root.find("ssd:System", NS)
    nested = system.find("ssd:Elements/ssd:System", NS)
    if nested is not None:
        raise ScenarioError(f"{origin}: system {system.get('name')} holds a system ({nested.get('name')}); the master "
                            f"runs components of one system: move the inner system's components into it")
    ours = None  # what a package of ours says beyond SSP
    for annotation in root.iterfind(".//ssc:Annotation", NS):
        if annotation.get("type") == ANNOTATION:
            ours = yaml.safe_load(annotation.find("st:Scenario", NS).text or "{}") or {}
    rest = ours or {}
    components, models = {}, {}
    for element in system.findall("ssd:Elements/ssd:Component", NS):
        components[element.get("name")] = {"fmu": str((folder / element.get("source")).resolve())}
        models[element.get("name")] = _model(components[element.get("name")]["fmu"])
    for element in system.findall("ssd:Elements/ssd:Component", NS):
        _apply_bindings(element, folder, origin, components, models, element.get("name"))
    _apply_bindings(system, folder, origin, components, models)
    connections = _connections(system, origin, models, suppressed=ours is not None)
    for component, multiple in rest.pop("step_multiples", {}).items():
        components[component]["step_multiple"] = multiple
    experiment = root.find("ssd:DefaultExperiment", NS)
    start = float(experiment.get("startTime", 0.0)) if experiment is not None else 0.0
    stop = float(experiment.get("stopTime", 1.0)) if experiment is not None else 1.0
    return {"name": name, "description": rest.pop("description", f"SSP package {origin.name}"),
            "components": components, "connections": connections,
            "experiment": {"start": start, "stop": stop, "step": rest.pop("step", (stop - start) / 1000)},
            "algorithm": rest.pop("algorithm", "jacobi"), **rest}


def _model(fmu: str):
    """The FMU's model description; None if it cannot be read (the system's check says why)."""
    from fmpy import read_model_description
    try:
        return read_model_description(fmu)
    except Exception:  # noqa: BLE001 (fmpy raises many kinds for a broken FMU)
        return None


def _variable(models: dict, end: tuple):
    """The model variable at a connection's end (component, connector); None for a system connector."""
    model = models.get(end[0])
    return next((v for v in model.modelVariables if v.name == end[1]), None) if model else None


def _apply_bindings(element, folder: Path, origin: Path, components: dict, models: dict, owner: str | None = None):
    """The parameter sets an element binds, from files or inline (``ssd:ParameterValues``)."""
    for binding in element.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS):
        prefix, source = binding.get("prefix", ""), binding.get("source")
        if source:
            parameter_set = ET.parse(folder / source).getroot()
            _apply_parameters(parameter_set, f"{origin}: {source}", components, models, owner, prefix)
        for parameter_set in binding.findall("ssd:ParameterValues/ssv:ParameterSet", NS):
            where = f"{origin}: the parameter values bound to {element.get('name')}"
            _apply_parameters(parameter_set, where, components, models, owner, prefix)


def _apply_parameters(parameter_set, where: str, components: dict, models: dict, owner, prefix: str):
    """Parameters and start values of a ``ssv:ParameterSet``, sorted into each component's
    sections; names (after ``prefix``) are relative to ``owner`` (a component's binding) or
    ``component.variable`` (the system's)."""
    for parameter in parameter_set.findall("ssv:Parameters/ssv:Parameter", NS):
        full = prefix + parameter.get("name")
        component, variable = (owner, full) if owner else full.partition(".")[::2]
        if component not in components:
            raise ScenarioError(f"{where}: parameter {full} names no component of the system")
        value_element = parameter[0]
        kind, text = value_element.tag.split("}")[1], value_element.get("value")
        if kind == "Binary":
            raise ScenarioError(f"{where}: parameter {full} is a Binary value; the master sets Real, Integer, "
                                f"Boolean, String and Enumeration (by item name) values")
        value = {"Real": float, "Integer": int, "Boolean": lambda v: v.strip() in ("true", "1")}.get(kind, str)(text)
        found = _variable(models, (component, variable))
        section = "parameters" if found is not None and found.causality == "parameter" else "start"
        components[component].setdefault(section, {})[variable] = value


def _connections(system, origin: Path, models: dict, suppressed: bool) -> list:
    """The system's connections as the scenario's, each from an output to an input (start and
    end do not say which way data flows); one through a connector of the system itself
    becomes a direct one. ``suppressed``: no unit conversion besides the transformations (a
    package of ours, whose transformations are the whole conversion)."""
    direct, feeding, fed = [], {}, {}
    for c in system.findall("ssd:Connections/ssd:Connection", NS):
        ends = [(c.get("startElement"), c.get("startConnector")), (c.get("endElement"), c.get("endConnector"))]
        if getattr(_variable(models, ends[0]), "causality", None) == "input" or \
                getattr(_variable(models, ends[1]), "causality", None) == "output":
            ends.reverse()
        transform = c.find("ssc:LinearTransformation", NS)
        leg = (*ends, None if transform is None else (float(transform.get("factor", 1.0)),
                                                      float(transform.get("offset", 0.0))),
               suppressed or c.get("suppressUnitConversion") == "true")
        if ends[0][0] is None and ends[1][0] is not None:
            fed.setdefault(ends[0][1], []).append(leg)
        elif ends[1][0] is None and ends[0][0] is not None:
            feeding.setdefault(ends[1][1], []).append(leg)
        elif ends[0][0] is not None:
            direct.append(leg)
    for connector, legs in fed.items():
        sources = feeding.get(connector, [])
        if len(sources) > 1:
            raise ScenarioError(f"{origin}: system connector {connector} is fed by "
                                f"{' and '.join('.'.join(s[0]) for s in sources)}; a connector takes one connection")
        if not sources:
            warnings.warn(f"{origin}: system connector {connector} is fed by nothing in the package; the inputs "
                          f"it feeds keep their start values: {', '.join('.'.join(leg[1]) for leg in legs)}")
        for source, (_, target, transform, suppress) in ((s, leg) for s in sources for leg in legs):
            direct.append((source[0], target, _composed(source[2], transform), source[3] and suppress))
    return [_link(models, *leg) for leg in direct]


def _composed(first, second):
    """Two linear transformations (factor, offset; None: none) one after the other."""
    if first is None or second is None:
        return first or second
    return second[0] * first[0], second[0] * first[1] + second[1]


def _link(models: dict, source: tuple, target: tuple, transform, suppress: bool) -> dict:
    """A scenario connection: SSP converts units (unless suppressed; where the FMUs' unit
    definitions tell how), then applies the transformation."""
    link = {"from": ".".join(source), "to": ".".join(target)}
    variables = _variable(models, source), _variable(models, target)
    differ = None not in variables and kind_of(variables[1]) == "Real" and \
        unit_of(variables[0]) != unit_of(variables[1])
    if differ and not suppress and transform is None:
        link["convert_units"] = True
    elif differ and not suppress:
        try:
            conversion = unit_conversion(SimpleNamespace(model=models[source[0]]), variables[0],
                                         SimpleNamespace(model=models[target[0]]), variables[1])
        except ValueError:  # units of different dimensions: the transformation as it is
            conversion = None
        transform = _composed(conversion, transform) if conversion else transform
    elif differ and transform is None:
        transform = (1.0, 0.0)  # the units differ, and no conversion is asked for
    if transform is not None:
        link["gain"], link["offset"] = transform
    return link


def scenario_source(path, unpack_to: Path) -> tuple:
    """What to load for ``path`` and the folder its relative paths start from: the path itself
    (None: its own folder), or an SSP package's system as a mapping and the folder it is
    unpacked to (an ``.ssp`` into ``unpack_to``, an ``.ssd`` where it lies; each checked
    against the SSP 1.0 schema)."""
    path = Path(path)
    if path.suffix == ".ssp":
        return import_ssp(path, unpack_to), unpack_to
    if path.suffix == ".ssd":
        if not path.is_file():
            raise ScenarioError(f"{path}: no such file")
        _check_schema(path, path)
        return _scenario_from_ssd(path, path.parent, _name(path), path), path.parent
    return path, None
