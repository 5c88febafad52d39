"""A scenario checked against its FMUs: every name resolved, every rule applied, before
anything is instantiated. The result, :class:`System`, is what the execution runs.
"""

import difflib
from dataclasses import dataclass, field
from pathlib import Path

from fmpy import read_model_description

from .errors import UserError
from .fmi_types import NUMERIC, kind_of, typed
from .graph import Loop, resolution_plan
from .resolver import resolve
from .scenario import Scenario, ScenarioError
from .signals import make_signal


@dataclass
class Component:
    name: str
    path: Path
    model: object  # fmpy ModelDescription
    variables: dict
    step_multiple: int
    start_values: dict
    real_time: bool = False  # drives hardware: the run is paced to the wall clock
    honours_declared_starts: bool = False  # starts from its modelDescription's start values (ours do)
    requirements: list = field(default_factory=list)  # what it needs of the algorithm (_check_requirements)


@dataclass
class Connection:
    source: tuple
    target: tuple
    gain: float
    offset: float
    target_type: str  # the input's kind (cosim.fmi_types.kind_of)


@dataclass
class System:
    scenario: Scenario
    components: dict  # name -> Component, in scenario order
    connections: list
    signals: list  # ((component, variable), callable)
    events: list  # (time, {(component, variable): value})
    record: list  # (component, variable)
    plan: list
    fail_if: list = field(default_factory=list)  # the scenario's FailConditions, checked against the FMUs
    warnings: list = field(default_factory=list)
    state_outputs: set = field(default_factory=set)  # outputs with no direct feedthrough
    inputs_of: dict = field(default_factory=dict)  # output -> the inputs of its component it depends on directly

    def needed_outputs(self):
        """Outputs the run reads: connected ones, recorded ones and those of fail_if."""
        needed = {(c, v) for c, v in self.record if self.components[c].variables[v].causality == "output"}
        return needed | {connection.source for connection in self.connections} | {c.target for c in self.fail_if}

    def unit(self, component, variable):
        return unit_of(self.components[component].variables[variable])

    @property
    def real_time(self) -> bool:
        return any(c.real_time for c in self.components.values())


def _a(word):
    """'a parameter', 'an input'."""
    return f"an {word}" if word[:1].lower() in "aeiou" else f"a {word}"


def unit_of(variable):
    if variable.unit:
        return variable.unit
    declared = getattr(variable, "declaredType", None)
    return getattr(declared, "unit", None) if declared else None


EXPONENTS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")  # an FMI BaseUnit's SI exponents


def unit_conversion(source: Component, source_variable, target: Component, target_variable):
    """How a value in the source's unit becomes one in the target's, by the FMUs' unit
    definitions: (gain, offset); None if the units are not comparable (no definitions);
    ValueError naming the two if their dimensions differ."""
    names = unit_of(source_variable), unit_of(target_variable)
    if names[0] == names[1]:
        return 1.0, 0.0
    bases = [next((u.baseUnit for u in c.model.unitDefinitions if u.name == name), None) if name else None
             for c, name in ((source, names[0]), (target, names[1]))]
    if None in bases:
        return None
    exponents = [tuple(getattr(b, e) for e in EXPONENTS) for b in bases]
    if exponents[0] != exponents[1]:
        raise ValueError(f"units of different dimensions ({names[0]} -> {names[1]})")
    (f_source, o_source), (f_target, o_target) = ((b.factor, b.offset) for b in bases)
    return f_source / f_target, (o_source - o_target) / f_target  # through SI: factor * value + offset


def build_system(scenario: Scenario) -> System:
    """Check ``scenario`` against its FMUs."""
    components = {name: _component(spec, scenario) for name, spec in scenario.components.items()}
    _check_once_per_process(scenario, components)
    connections = _connections(scenario, components)
    fed = {c.target for c in connections}
    signals = []
    for spec in scenario.inputs:
        component = _known_component(components, spec.target[0], spec.where)
        variable = _variable(component, spec.target[1], spec.where)
        if variable.causality != "input":
            raise ScenarioError(f"{spec.where}: {'.'.join(spec.target)} is {_a(variable.causality)}, "
                                f"not an input; signals drive inputs")
        if spec.target in fed:
            raise ScenarioError(f"{spec.where}: {'.'.join(spec.target)} is connected already; "
                                f"remove the signal or the connection")
        if kind_of(variable) != "Real":
            raise ScenarioError(f"{spec.where}: {'.'.join(spec.target)} is {_a(kind_of(variable))} input; "
                                f"signals drive Real inputs: set it under start or with events")
        signals.append((spec.target, make_signal(spec, scenario.folder)))
    driven = fed | {target for target, _ in signals}
    events = [(event.time, _event_values(event, components, driven)) for event in scenario.events]
    warnings = _unconnected_inputs(components, driven)
    record = _record(scenario, components, warnings)
    system = System(scenario, components, connections, signals, events, record, plan=[],
                    fail_if=_fail_conditions(scenario, components), warnings=warnings)
    system.plan = _plan(system)
    _check_requirements(system, {name: c.start_values for name, c in components.items()})
    return system


def start_values_with(system: System, values: dict) -> dict:
    """Per component, its start values with ``values`` ((component, variable) -> value, text
    parsed as the variable's type) over them; checked as a scenario's are."""
    start_values = {name: dict(c.start_values) for name, c in system.components.items()}
    for (name, variable_name), value in values.items():
        where = f"set {name}.{variable_name}"
        component = _known_component(system.components, name, where)
        variable = _variable(component, variable_name, where)
        if variable.causality not in ("parameter", "input") and variable.initial not in ("exact", "approx"):
            raise ScenarioError(f"{where}: {variable_name} has no settable start value "
                                f"(causality {variable.causality}, initial {variable.initial})")
        if any(target == (name, variable_name) for target, _ in system.signals):
            raise ScenarioError(f"{where}: the scenario's signal drives this input (its inputs: {name}.{variable_name}); "
                                f"change the signal in the scenario file instead")
        start_values[name][variable_name] = _typed(variable, value, where, text=True)
    _check_requirements(system, start_values)
    return start_values


def _component(spec, scenario):
    try:
        path = resolve(spec.fmu, scenario.folder)
    except UserError as error:
        raise ScenarioError(f"{spec.where}.fmu: {error}") from None
    try:
        model = read_model_description(path)
    except Exception as error:  # noqa: BLE001 (fmpy raises many kinds for a broken FMU)
        reason = "; ".join(line.strip(" -") for line in str(error).splitlines() if line.strip())
        raise ScenarioError(f"{spec.where}.fmu: {path.name} is not a readable FMU: {reason}") from None
    if model.coSimulation is None:
        raise ScenarioError(f"{spec.where}.fmu: {path.name} has no co-simulation interface; "
                            f"the master runs FMI 2.0 and 3.0 co-simulation FMUs")
    _check_binary(path, model, f"{spec.where}.fmu")
    _check_step_size(model, spec, scenario)
    component = Component(spec.name, path, model, {v.name: v for v in model.modelVariables},
                          spec.step_multiple, {}, *(_our_annotation(path).get(flag) == "true"
                                                    for flag in ("realTime", "honoursDeclaredStarts")),
                          requirements=_our_requirements(path))
    for name, value in spec.parameters.items():
        variable = _variable(component, name, spec.value_lines[name])
        if variable.causality != "parameter":
            raise ScenarioError(f"{spec.value_lines[name]}: {name} is {_a(variable.causality)}, not a "
                                f"parameter; move it to start")
        component.start_values[name] = _typed(variable, value, spec.value_lines[name])
    for name, value in spec.start.items():
        variable = _variable(component, name, spec.value_lines[name])
        if variable.causality == "parameter":
            raise ScenarioError(f"{spec.value_lines[name]}: {name} is a parameter; move it to parameters")
        if variable.causality != "input" and variable.initial not in ("exact", "approx"):
            raise ScenarioError(f"{spec.value_lines[name]}: {name} has no settable start value "
                                f"(causality {variable.causality}, initial {variable.initial})")
        component.start_values[name] = _typed(variable, value, spec.value_lines[name])
    return component


def _check_binary(path: Path, model, where: str):
    """The FMU has a binary for this platform (fmpy's platform names: linux64, x86_64-linux)."""
    import zipfile
    from fmpy import platform, platform_tuple, sharedLibraryExtension
    folder = platform_tuple if model.fmiVersion.startswith("3") else platform
    wanted = f"binaries/{folder}/{model.coSimulation.modelIdentifier}{sharedLibraryExtension}"
    with zipfile.ZipFile(path) as archive:
        names = archive.namelist()
    if wanted not in names:
        offered = sorted({n.split("/")[1] for n in names if n.startswith("binaries/") and n.count("/") > 1})
        raise ScenarioError(f"{where}: {path.name} has no binary for this platform ({wanted} is missing; it has "
                            f"{', '.join(offered) or 'no binaries'}); get a build of it for {folder}")


def _check_once_per_process(scenario, components):
    """An FMU that can be instantiated only once per process is one component at most."""
    users = {}
    for name, component in components.items():
        if component.model.coSimulation.canBeInstantiatedOnlyOncePerProcess:
            users.setdefault(component.model.guid, []).append(name)
    for names in users.values():
        if len(names) > 1:
            first = components[names[0]]
            raise ScenarioError(f"{scenario.components[names[1]].where}.fmu: {first.path.name} can be instantiated "
                                f"only once per process, and components {', '.join(names)} all use it; keep one")


def _check_step_size(model, spec, scenario):
    """An FMU that cannot handle a variable communication step gets the same step every time:
    with a step multiple, the run's last step must not be a shorter one."""
    multiple = spec.step_multiple
    if not model.coSimulation.canHandleVariableCommunicationStepSize and scenario.steps % multiple:
        raise ScenarioError(f"{spec.where}: {model.modelName} cannot handle a variable communication step "
                            f"size, and with step_multiple {multiple} its last step would be shorter "
                            f"({scenario.steps % multiple} of {multiple} macro steps); make the run a whole "
                            f"number of its steps")


def _our_annotation(path: Path) -> dict:
    """The attributes of the FMU's ``org.singletrack`` VendorAnnotation: ``realTime`` asks for
    a wall-clock run (our NXTRobot), ``honoursDeclaredStarts`` says that the FMU starts from
    its modelDescription's start values (all of ours)."""
    tool = _our_tool(path)
    found = tool.find("FMU") if tool is not None else None
    attributes = dict(found.attrib) if found is not None else {}
    if tool is not None and tool.find("RealTime") is not None:  # an NXTRobot.fmu built before 2026-12-16
        attributes["realTime"] = "true"
    return attributes


def _our_requirements(path: Path) -> list:
    """The attributes of each ``Requires`` element in the annotation: what the FMU needs of the
    algorithm (:func:`_check_requirements`)."""
    tool = _our_tool(path)
    return [dict(element.attrib) for element in tool.iterfind("FMU/Requires")] if tool is not None else []


def _our_tool(path: Path):
    """The FMU's ``org.singletrack`` Tool element in its VendorAnnotations, or None."""
    import zipfile
    from xml.etree import ElementTree
    with zipfile.ZipFile(path) as archive:
        root = ElementTree.fromstring(archive.read("modelDescription.xml"))
    return root.find("VendorAnnotations/Tool[@name='org.singletrack']")


def _check_requirements(system: System, start_values: dict):
    """Refuse a run whose algorithm an FMU declares it cannot take (a ``Requires`` element:
    while its ``parameter`` is ``value``, the ``algorithm``), its parameters as ``start_values``
    (component -> name -> value) set them."""
    scenario = system.scenario
    for name, component in system.components.items():
        for requirement in component.requirements:
            variable = component.variables.get(requirement["parameter"])
            if variable is None:
                continue
            value = start_values[name].get(variable.name, typed(variable, variable.start, True))
            if value != typed(variable, requirement["value"], True) or scenario.algorithm == requirement["algorithm"]:
                continue
            items = getattr(getattr(variable, "declaredType", None), "items", None) or []
            label = next((f"{value} ({item.name})" for item in items if int(item.value) == value), str(value))
            needed = requirement["algorithm"]
            raise ScenarioError(f"{scenario.origin}: component {name} ({component.path.name}) with {variable.name} = "
                                f"{label} needs the {needed} algorithm, not {scenario.algorithm}: "
                                f"{requirement['reason']}; set algorithm: {needed} (or run with --algorithm {needed})")


def _known_component(components, name, where):
    if name not in components:
        close = difflib.get_close_matches(name, components, n=1)
        hint = f"did you mean {close[0]}?" if close else f"the components are {', '.join(components)}"
        raise ScenarioError(f"{where}: no component '{name}'; {hint}")
    return components[name]


def _variable(component, name, where):
    if name not in component.variables:
        close = difflib.get_close_matches(name, component.variables, n=3)
        hint = f"did you mean {', '.join(close)}?" if close else \
            f"see the FMU's variables (`fmpy info {component.path}`)"
        raise ScenarioError(f"{where}: {component.path.name} (component {component.name}) has no "
                            f"variable '{name}'; {hint}")
    return component.variables[name]


def _typed(variable, value, where, text=False):
    try:
        return typed(variable, value, text)
    except ValueError as error:
        raise ScenarioError(f"{where}: {error}") from None


def _connections(scenario, components):
    connections, fed = [], {}
    for spec in scenario.connections:
        source_component = _known_component(components, spec.source[0], spec.where)
        target_component = _known_component(components, spec.target[0], spec.where)
        source = _variable(source_component, spec.source[1], spec.where)
        target = _variable(target_component, spec.target[1], spec.where)
        text = f"{'.'.join(spec.source)} -> {'.'.join(spec.target)}"
        if source.causality != "output":
            raise ScenarioError(f"{spec.where}: {text}: {'.'.join(spec.source)} is {_a(source.causality)}, "
                                f"not an output; connect an output to an input")
        if target.causality != "input":
            raise ScenarioError(f"{spec.where}: {text}: {'.'.join(spec.target)} is {_a(target.causality)}, "
                                f"not an input; connect an output to an input")
        if spec.target in fed:
            raise ScenarioError(f"{spec.where}: {text}: {'.'.join(spec.target)} is fed already by "
                                f"{fed[spec.target]}; an input takes one connection")
        source_kind, target_kind = kind_of(source), kind_of(target)
        if target_kind != "Real" and source_kind != target_kind:
            raise ScenarioError(f"{spec.where}: {text}: {_a(source_kind)} output cannot feed "
                                f"{_a(target_kind)} input; kinds must match (or feed a Real input)")
        if source_kind not in NUMERIC:
            raise ScenarioError(f"{spec.where}: {text}: {source_kind} variables cannot be connected")
        gain, offset = spec.gain, spec.offset
        if target_kind != "Real" and (spec.transformed or spec.convert_units):
            raise ScenarioError(f"{spec.where}: {text}: gain, offset and convert_units apply to Real inputs only")
        if not spec.transformed:
            gain, offset = _unit_conversion(spec, text, source_component, source, target_component, target)
        fed[spec.target] = ".".join(spec.source)
        connections.append(Connection(spec.source, spec.target, gain, offset, target_kind))
    return connections


def _unit_conversion(spec, text, source_component, source, target_component, target) -> tuple:
    """(gain, offset) of a connection given none: 1, 0 for the same unit; the conversion
    between the units' definitions if the scenario asks for it (``convert_units``)."""
    names = unit_of(source), unit_of(target)
    if kind_of(target) != "Real" or None in names:
        return 1.0, 0.0
    try:
        conversion = unit_conversion(source_component, source, target_component, target)
    except ValueError as error:
        raise ScenarioError(f"{spec.where}: {text}: {error}; connect matching variables, or give gain/offset "
                            f"if you mean it") from None
    if conversion is None:
        raise ScenarioError(f"{spec.where}: {text}: units differ ({names[0]} -> {names[1]}) and the FMUs do "
                            f"not define both; give the conversion as gain/offset (gain: 1.0 if they are the same)")
    if abs(conversion[0] - 1.0) <= 1e-12 and abs(conversion[1]) <= 1e-12:
        return 1.0, 0.0  # the same unit by its definition (N*m, N.m)
    if not spec.convert_units:
        raise ScenarioError(f"{spec.where}: {text}: units differ ({names[0]} -> {names[1]}: gain "
                            f"{conversion[0]:.6g}, offset {conversion[1]:.6g}); add convert_units: true "
                            f"to convert by the FMUs' unit definitions, or give gain/offset")
    return conversion


def _event_values(event, components, driven):
    values = {}
    for (name, variable_name), value in event.values.items():
        component = _known_component(components, name, event.where)
        variable = _variable(component, variable_name, event.where)
        label = f"{name}.{variable_name}"
        if variable.causality == "input":
            if (name, variable_name) in driven:
                raise ScenarioError(f"{event.where}: {label} is connected or has a signal, which would "
                                    f"overwrite the event; set an unconnected input")
        elif variable.causality == "parameter":
            if variable.variability != "tunable":
                raise ScenarioError(f"{event.where}: parameter {label} is {variable.variability}: it "
                                    f"cannot change during a run; set it under parameters")
        else:
            raise ScenarioError(f"{event.where}: {label} is {_a(variable.causality)}; events set "
                                f"unconnected inputs and tunable parameters")
        values[(name, variable_name)] = _typed(variable, value, event.where)
    return values


def _fail_conditions(scenario, components):
    for condition in scenario.fail_if:
        component = _known_component(components, condition.target[0], condition.where)
        variable = _variable(component, condition.target[1], condition.where)
        if variable.causality != "output" or kind_of(variable) not in NUMERIC:
            raise ScenarioError(f"{condition.where}: {condition.text}: {'.'.join(condition.target)} is "
                                f"{_a(kind_of(variable))} {variable.causality}; fail_if tests numeric outputs")
    return scenario.fail_if


def _record(scenario, components, warnings: list):
    """What is recorded: the scenario's list, or every numeric output (the others named in
    ``warnings``); what is plotted is recorded too."""
    if scenario.record is None:
        outputs = [(name, v) for name, c in components.items() for v in c.model.modelVariables
                   if v.causality == "output"]
        record = [(name, v.name) for name, v in outputs if kind_of(v) in NUMERIC]
        skipped = [f"{name}.{v.name} ({kind_of(v)})" for name, v in outputs if kind_of(v) not in NUMERIC]
        if skipped:
            warnings.append(f"not recorded: {', '.join(skipped)}; result columns hold numbers and Booleans")
    else:
        record = list(scenario.record)
    for plot in scenario.plots:  # what is plotted is recorded
        for signal in plot.signals + ([plot.x] if plot.x else []):
            if signal not in record:
                record.append(signal)
    for name, variable in record:
        component = _known_component(components, name, f"{scenario.origin}: record/plots: {name}.{variable}")
        found = _variable(component, variable, f"{scenario.origin}: record/plots: {name}.{variable}")
        if kind_of(found) not in NUMERIC:
            raise ScenarioError(f"{scenario.origin}: record: {name}.{variable} is {_a(kind_of(found))}; "
                                f"only numbers and Booleans are recorded")
    return record


def _unconnected_inputs(components, driven):
    """Warnings for inputs nothing drives and whose start value the scenario does not give."""
    warnings = []
    for name, component in components.items():
        for variable in component.model.modelVariables:
            if variable.causality == "input" and (name, variable.name) not in driven \
                    and variable.name not in component.start_values:
                value = component.start_values.get(variable.name, variable.start)
                warnings.append(f"input {name}.{variable.name} is not connected and has no signal: it "
                                f"stays at its start value {value}")
    return warnings


def _plan(system):
    needed = system.needed_outputs()
    feedthrough = {}
    for name, component in system.components.items():
        inputs = [v for v in component.model.modelVariables if v.causality == "input"]
        outputs = {u.variable.name: u for u in component.model.outputs}
        for variable in component.model.modelVariables:
            if variable.causality != "output":
                continue
            unknown = outputs.get(variable.name)
            depends = inputs if unknown is None or unknown.dependencies is None else \
                [d for d in unknown.dependencies if d.causality == "input"]
            for dependency in depends:
                feedthrough.setdefault((name, dependency.name), set()).add((name, variable.name))
            system.inputs_of[(name, variable.name)] = {(name, dependency.name) for dependency in depends}
            if not depends:
                system.state_outputs.add((name, variable.name))
    plan = resolution_plan([(c.source, c.target) for c in system.connections], needed, feedthrough)
    for step in plan:
        if isinstance(step, Loop):
            _check_loop(system, step)
    return plan


def _check_loop(system, loop):
    cycle = " -> ".join(loop.cycle)
    members = [system.components[name] for name in loop.components]
    stateless = [c.name for c in members if not c.model.coSimulation.canGetAndSetFMUstate]
    if stateless:
        raise ScenarioError(f"{system.scenario.origin}: algebraic loop {cycle} (components "
                            f"{', '.join(loop.components)}): {', '.join(stateless)} cannot get and set "
                            f"its FMU state, so the loop cannot be iterated with rollback; break the "
                            f"loop (an output without direct feedthrough in it) or use FMUs that can")
    if len({c.step_multiple for c in members}) > 1:
        raise ScenarioError(f"{system.scenario.origin}: algebraic loop {cycle}: its components step at "
                            f"different rates; give them the same step_multiple")
    system.warnings.append(f"algebraic loop {cycle} (components {', '.join(loop.components)}) is "
                           f"solved by fixed-point iteration with rollback, tolerance "
                           f"{system.scenario.loop_tolerance:g}")
