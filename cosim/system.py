"""A scenario checked against its FMUs: every name resolved, every rule applied, before
anything is instantiated. The result, :class:`System`, is what the execution runs.
"""

import difflib
from dataclasses import dataclass, field
from pathlib import Path

from fmpy import read_model_description

from .errors import UserError
from .fmi_types import NUMERIC, typed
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


@dataclass
class Connection:
    source: tuple
    target: tuple
    gain: float
    offset: float
    target_type: str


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


def build_system(scenario: Scenario) -> System:
    """Check ``scenario`` against its FMUs."""
    components = {name: _component(spec, scenario) for name, spec in scenario.components.items()}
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
        signals.append((spec.target, make_signal(spec, scenario.folder)))
    driven = fed | {target for target, _ in signals}
    events = [(event.time, _event_values(event, components, driven)) for event in scenario.events]
    record = _record(scenario, components)
    warnings = _unconnected_inputs(components, driven)
    system = System(scenario, components, connections, signals, events, record, plan=[],
                    fail_if=_fail_conditions(scenario, components), warnings=warnings)
    system.plan = _plan(system)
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
        start_values[name][variable_name] = _typed(variable, value, where, text=True)
    return start_values


def _component(spec, scenario):
    try:
        path = resolve(spec.fmu, scenario.folder)
    except UserError as error:
        raise ScenarioError(f"{spec.where}.fmu: {error}") from None
    try:
        model = read_model_description(path)
    except Exception as error:  # noqa: BLE001 (fmpy raises many kinds for a broken FMU)
        raise ScenarioError(f"{spec.where}.fmu: {path.name} is not a readable FMU: {error}") from None
    if model.coSimulation is None:
        raise ScenarioError(f"{spec.where}.fmu: {path.name} has no co-simulation interface; "
                            f"the master runs FMI 2.0 co-simulation FMUs")
    component = Component(spec.name, path, model, {v.name: v for v in model.modelVariables},
                          spec.step_multiple, {}, _declares_real_time(path))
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


def _declares_real_time(path: Path) -> bool:
    """True if the FMU's VendorAnnotations ask for a wall-clock run (our NXTRobot does)."""
    import zipfile
    from xml.etree import ElementTree
    with zipfile.ZipFile(path) as archive:
        root = ElementTree.fromstring(archive.read("modelDescription.xml"))
    return any(tool.get("name") == "org.singletrack" and tool.find("RealTime") is not None
               for tool in root.iterfind("VendorAnnotations/Tool"))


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
        if target.type != "Real" and source.type != target.type:
            raise ScenarioError(f"{spec.where}: {text}: {_a(source.type)} output cannot feed "
                                f"{_a(target.type)} input; types must match (or feed a Real input)")
        if source.type not in NUMERIC:
            raise ScenarioError(f"{spec.where}: {text}: {source.type} variables cannot be connected")
        source_unit, target_unit = unit_of(source), unit_of(target)
        transformed = spec.gain != 1.0 or spec.offset != 0.0
        if source_unit and target_unit and source_unit != target_unit and not transformed:
            raise ScenarioError(f"{spec.where}: {text}: units differ ({source_unit} -> {target_unit}); "
                                f"give the conversion as gain/offset or connect matching variables")
        if target.type != "Real" and transformed:
            raise ScenarioError(f"{spec.where}: {text}: gain and offset apply to Real inputs only")
        fed[spec.target] = ".".join(spec.source)
        connections.append(Connection(spec.source, spec.target, spec.gain, spec.offset, target.type))
    return connections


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
        if variable.causality != "output" or variable.type not in NUMERIC:
            raise ScenarioError(f"{condition.where}: {condition.text}: {'.'.join(condition.target)} is "
                                f"{_a(variable.type)} {variable.causality}; fail_if tests numeric outputs")
    return scenario.fail_if


def _record(scenario, components):
    if scenario.record is None:
        record = [(name, v.name) for name, c in components.items()
                  for v in c.model.modelVariables if v.causality == "output"]
    else:
        record = list(scenario.record)
    for plot in scenario.plots:  # what is plotted is recorded
        for signal in plot.signals + ([plot.x] if plot.x else []):
            if signal not in record:
                record.append(signal)
    for name, variable in record:
        component = _known_component(components, name, f"{scenario.origin}: record/plots: {name}.{variable}")
        found = _variable(component, variable, f"{scenario.origin}: record/plots: {name}.{variable}")
        if found.type not in NUMERIC:
            raise ScenarioError(f"{scenario.origin}: record: {name}.{variable} is {_a(found.type)}; "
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
