"""FMI plumbing shared by every singletrack FMU.

Each FMU bundles a copy of this module inside a package of its own name
(``singletrack_<fmu>_model.plumbing``), so FMUs loaded into one Python process
never share it. The physics modules only declare variables and implement
:meth:`SingletrackSlave.advance`; everything FMI-specific lives here:

- variable declaration with unit, description, range and output dependencies;
- the modelDescription additions pythonfmu does not write (units, min/max,
  ModelStructure dependencies, InitialUnknowns);
- parameter range checks at initialisation and after tunable changes;
- the step guard (non-positive step, non-finite inputs or states) and the rule that
  no exception leaves the FMU;
- get/set FMU state covering internal state that is not a registered variable.
"""

import copy
import math
from functools import partial
from dataclasses import dataclass, field
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Boolean, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Status


def _version() -> str:
    """The singletrack version that builds the FMU (written into its modelDescription then;
    a host without the package installed gets "unknown", which nothing reads)."""
    try:
        from importlib.metadata import version
        return version("singletrack")
    except Exception:  # noqa: BLE001 (any host, any Python: never fail here)
        return "unknown"


VERSION = _version()

#: SI base-unit exponents of every unit the FMUs use (FMI 2.0 BaseUnit attributes).
UNITS = {
    "1": {},
    "s": {"s": 1},
    "m": {"m": 1},
    "kg": {"kg": 1},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "kg.m2": {"kg": 1, "m": 2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    "N.m/A": {"kg": 1, "m": 2, "s": -2, "A": -1},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
    "kg.m": {"kg": 1, "m": 1},
    "V": {"kg": 1, "m": 2, "s": -3, "A": -1},
    "V.s/rad": {"kg": 1, "m": 2, "s": -2, "A": -1, "rad": -1},
    "V/(N.m)": {"s": -1, "A": -1},
    "V/(N.m)3": {"kg": -2, "m": -4, "s": 3, "A": -1},
    "rad/(s.V)": {"kg": -1, "m": -2, "s": 2, "A": 1, "rad": 1},
    "A": {"A": 1},
    "Ohm": {"kg": 1, "m": 2, "s": -3, "A": -2},
    "H": {"kg": 1, "m": 2, "s": -2, "A": -2},
    "s/rad": {"s": 1, "rad": -1},
    "1/A": {"A": -1},
    "1/s": {"s": -1},
}

#: The physical quantity of each unit the FMUs use but "1" (each a SimpleType of the FMU's
#: TypeDefinitions, which its variables of that unit declare), named as Modelica's SI types
#: where one exists, by which tools match and show variables.
QUANTITIES = {
    "s": "Time", "m": "Length", "kg": "Mass", "rad": "Angle", "rad/s": "AngularVelocity",
    "rad/s2": "AngularAcceleration", "m/s": "Velocity", "m/s2": "Acceleration", "kg.m2": "MomentOfInertia",
    "N.m": "Torque", "N.m.s/rad": "RotationalDampingConstant", "N.m/A": "ElectricalTorqueConstant",
    "N.m/rad": "RotationalSpringConstant", "kg.m": "MassMoment", "V": "Voltage", "V.s/rad": "BackEMFConstant",
    "V/(N.m)": "VoltagePerTorque", "V/(N.m)3": "VoltagePerCubedTorque", "rad/(s.V)": "SpeedPerVoltage",
    "A": "Current", "Ohm": "Resistance", "H": "Inductance", "s/rad": "ReciprocalAngularVelocity",
    "1/A": "ReciprocalCurrent", "1/s": "Frequency",
}

#: Display units offered to tools (name, factor from the SI unit).
DISPLAY_UNITS = {
    "rad": ("deg", 180.0 / math.pi),
    "rad/s": ("deg/s", 180.0 / math.pi),
}


@dataclass(frozen=True)
class Selector:
    """A choice an FMU offers, as an FMI Enumeration type: named items valued 0, 1, ... in
    their order. FMUs that offer the same choice share one type, so that a value means the
    same in each."""

    name: str
    description: str
    items: tuple  # (item name, description) pairs


@dataclass(frozen=True)
class AlgorithmRequirement:
    """What an FMU needs of the master while its parameter ``parameter`` is ``value``: the
    co-simulation ``algorithm``; ``reason`` says why. Written into the modelDescription's org.singletrack
    annotation (a Requires element in its FMU element), checked by cosim.system before a run."""

    parameter: str
    value: int
    algorithm: str
    reason: str


@dataclass
class VariableInfo:
    """What pythonfmu's variable classes do not carry."""

    unit: str | None = None
    minimum: float | None = None
    maximum: float | None = None
    above: float | None = None  # strict lower bound (exclusive)
    default: float | None = None  # a Real parameter's start value, the physical one
    depends_on: tuple = field(default_factory=tuple)
    selector: Selector | None = None  # an Enumeration's type


class SingletrackSlave(Fmi2Slave):
    """Base of all singletrack FMUs: declare variables, implement :meth:`advance`."""

    #: Attributes that are state but not registered variables (saved by get FMU state).
    internal_state: tuple = ()
    #: True for an FMU that drives hardware: the master then paces the run to the wall clock.
    real_time: bool = False
    #: What it needs of the master's algorithm (AlgorithmRequirement), by parameter value.
    algorithm_requirements: tuple = ()
    #: False for an FMU whose state cannot be saved and restored (hardware).
    can_roll_back: bool = True
    #: The units its variables may use: name -> SI base-unit exponents.
    unit_definitions: dict = UNITS

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.author = "singletrack"
        self.license = "MIT"
        self.version = VERSION
        self.copyright = "Copyright (c) the singletrack authors; MIT licence"
        self._info: dict[str, VariableInfo] = {}
        self._parameters_changed = False
        self._parameter_problem: str | None = None  # the first parameter out of range
        self._broken: str | None = None  # an internal failure; every later step is refused
        self._accessors = {kind: ({}, {}) for kind in (Real, Integer, Boolean, String)}  # vr -> getter, setter
        self._real_input_names: dict = {}  # vr -> name
        self._non_finite_inputs: dict = {}  # names of Real inputs last set to NaN or Inf (ordered)
        self._real_outputs: list = []  # (name, getter) pairs checked for NaN/Inf after every step
        self._declared_starts = _declared_start_values(self.resources)

    # --- declaring variables -------------------------------------------------

    def parameter(self, name, start, unit, description, *, minimum=None, maximum=None,
                  above=None, tunable=True):
        """A Real parameter, checked against its range at initialisation."""
        setattr(self, name, float(start))
        self._register(Real(name, causality=Fmi2Causality.parameter,
                            variability=Fmi2Variability.tunable if tunable else Fmi2Variability.fixed,
                            description=description,
                            setter=lambda value: self._set_parameter(name, float(value))),
                       VariableInfo(unit, minimum, maximum, above, default=float(start)))

    def integer_parameter(self, name, start, description, *, minimum=None, maximum=None):
        """An Integer parameter (a selector, a count or a seed), fixed after initialisation."""
        setattr(self, name, int(start))
        self._register(Integer(name, causality=Fmi2Causality.parameter,
                               variability=Fmi2Variability.fixed, description=description,
                               setter=lambda value: self._set_parameter(name, int(value))),
                       VariableInfo(None, minimum, maximum))

    def selector_parameter(self, name, selector: Selector, start: int, description, *, offered=None):
        """An Enumeration parameter: one of ``selector``'s items (``offered``: the values this
        FMU implements, default all), fixed after initialisation."""
        offered = tuple(offered if offered is not None else range(len(selector.items)))
        setattr(self, name, int(start))
        self._register(Integer(name, causality=Fmi2Causality.parameter,
                               variability=Fmi2Variability.fixed, description=description,
                               setter=lambda value: self._set_parameter(name, int(value))),
                       VariableInfo(None, min(offered), max(offered), selector=selector))

    def boolean_parameter(self, name, start, description):
        """A Boolean parameter (a switch), fixed after initialisation."""
        setattr(self, name, bool(start))
        self._register(Boolean(name, causality=Fmi2Causality.parameter,
                               variability=Fmi2Variability.fixed, description=description,
                               setter=lambda value: self._set_parameter(name, bool(value))),
                       VariableInfo())

    def string_parameter(self, name, start, description):
        """A String parameter (an address, a name), fixed after initialisation."""
        setattr(self, name, str(start))
        self._register(String(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                              description=description), VariableInfo())

    def input(self, name, start, unit, description):
        """A continuous Real input."""
        setattr(self, name, float(start))
        self._register(Real(name, causality=Fmi2Causality.input, variability=Fmi2Variability.continuous,
                            description=description), VariableInfo(unit))

    def integer_input(self, name, start, description):
        """A discrete Integer input (a sensor's counts)."""
        setattr(self, name, int(start))
        self._register(Integer(name, causality=Fmi2Causality.input, variability=Fmi2Variability.discrete,
                               description=description), VariableInfo())

    def boolean_input(self, name, start, description):
        """A discrete Boolean input (a switch the scenario or a controller flips)."""
        setattr(self, name, bool(start))
        self._register(Boolean(name, causality=Fmi2Causality.input, variability=Fmi2Variability.discrete,
                               description=description), VariableInfo())

    def output(self, name, unit, description, *, start=None, depends_on=(), getter=None,
               kind=Real, variability=Fmi2Variability.continuous):
        """An output.

        With ``start`` the output is a state whose start value the importer may set
        (``initial="exact"``); without it the output is calculated from the state and
        the inputs named in ``depends_on`` (its direct feedthrough).
        """
        if start is not None:
            setattr(self, name, start)
        initial = Fmi2Initial.exact if start is not None else Fmi2Initial.calculated
        self._register(kind(name, causality=Fmi2Causality.output, variability=variability,
                            initial=initial, description=description, getter=getter),
                       VariableInfo(unit, depends_on=tuple(depends_on)))

    def _register(self, variable, info):
        """Register ``variable`` and file its accessors by value reference. A plain attribute is
        read and written by ``partial(getattr/setattr)``: C calls, where pythonfmu's default
        accessors are Python lambdas, and every get and set of the master goes through them."""
        name = variable.name
        if name in self._declared_starts and hasattr(self, name):  # the modelDescription's start is the FMU's
            kind, text = self._declared_starts[name]
            try:
                setattr(self, name, _parsed(kind, text))
            except ValueError:
                self._broken = f"modelDescription.xml: the start value '{text}' of {name} is not a {kind}"
        if variable.getter is None:
            variable.getter = partial(getattr, self, name)
        if variable.setter is None and hasattr(self, name) and variable.variability != Fmi2Variability.constant:
            variable.setter = partial(setattr, self, name)
        self._info[name] = info
        self.register_variable(variable)
        getters, setters = self._accessors[type(variable)]
        getters[variable.value_reference] = variable.getter
        if variable.setter is not None:
            setters[variable.value_reference] = variable.setter
        if isinstance(variable, Real) and variable.causality == Fmi2Causality.input:
            self._real_input_names[variable.value_reference] = name

    def _set_parameter(self, name, value):
        setattr(self, name, value)
        self._parameters_changed = True

    # --- lifecycle -------------------------------------------------------------
    # No exception may leave this class: pythonfmu 0.7 turns it into fmi2Fatal and then
    # releases the Python instance twice, which crashes the process later. Failures are
    # logged at error level and reported by refusing the next step, which the FMU's front
    # (fmus/front.c) turns into fmi2Error, as it does an initialisation that logged one.

    def exit_initialization_mode(self):
        # The outputs a step computes; not those fed through from inputs: at the step's end the
        # importer has not set the new inputs yet, and reading a sampled one there would take
        # its sample from the old inputs.
        self._real_outputs = [(v.name, v.getter) for v in self.vars.values() if isinstance(v, Real)
                              and v.causality == Fmi2Causality.output and not self._info[v.name].depends_on]
        self._parameter_problem = self._check_parameters()
        if self._broken:  # already at instantiation (a start value its modelDescription spoils)
            self.log(self._broken, Fmi2Status.error)
        elif self._parameter_problem:
            self.log(self._parameter_problem, Fmi2Status.error)
        else:
            self._guarded("initialization", self.initialize)
        self.changed()

    def initialize(self):
        """Compute what depends on parameters and start values (override as needed)."""

    def do_step(self, current_time, step_size):
        if self._parameters_changed:
            self._parameter_problem = self._check_parameters()
        problem = self._parameter_problem or self._broken
        if problem is None and not step_size > 0.0:
            problem = (f"doStep at t={current_time} s with communication step {step_size} s: "
                       f"the step must be positive")
        if problem is None and self._non_finite_inputs:
            problem = f"input {next(iter(self._non_finite_inputs))} is not finite at t={current_time} s"
        if problem is not None:
            self.log(problem, Fmi2Status.error)
            return False
        try:
            self.advance(current_time, step_size)
        except Exception as error:  # noqa: BLE001 (see the note above: nothing may escape)
            return self._break(f"the step from t={current_time} s", error)
        self.changed()
        bad_output = _first_non_finite(self._real_outputs)
        if bad_output:
            self.log(f"output {bad_output} became non-finite in the step from t={current_time} s",
                     Fmi2Status.error)
            return False
        return True

    def advance(self, time, step):
        """Advance the model from ``time`` by ``step`` seconds with the inputs held."""
        raise NotImplementedError

    def changed(self):
        """Called after every set, step, state restore and the initialisation: forget what was
        computed from the inputs, parameters and state (override to keep derived outputs
        computed once)."""

    def log(self, msg, status=Fmi2Status.ok, category=None, debug=None):
        """Log with the instance's name in front: pythonfmu 0.7 hands the messages of every
        pythonfmu FMU in a process to the logger of the last one instantiated."""
        super().log(f"[{self.instance_name}] {msg}", status, category)

    def _break(self, what, error):
        """Log an internal failure and refuse every later step; returns False. When the
        numbers ran out of range, the parameters far from their physical values are named."""
        self._broken = f"{what} failed: {error!r}"
        if isinstance(error, (ArithmeticError, ValueError)):
            suspects = self._far_parameters()
            if suspects:
                self._broken = (f"{what} failed: {error} (the numbers ran out of range; far from their "
                                f"physical values: {', '.join(suspects)})")
        self.log(self._broken, Fmi2Status.error)
        return False

    def _guarded(self, what, function, *args):
        """Run ``function``; on an exception, log it, mark the FMU broken and return False."""
        try:
            function(*args)
            return True
        except Exception as error:  # noqa: BLE001
            return self._break(what, error)

    def get_real(self, vrs):
        return self._get(Real, vrs, math.nan)

    def get_integer(self, vrs):
        return self._get(Integer, vrs, 0)

    def get_boolean(self, vrs):
        return self._get(Boolean, vrs, False)

    def get_string(self, vrs):
        return self._get(String, vrs, "")

    def set_real(self, vrs, values):
        if self._set(Real, vrs, values) and (self._non_finite_inputs or not math.isfinite(sum(values))):
            for vr, value in zip(vrs, values):
                if vr in self._real_input_names:
                    name = self._real_input_names[vr]
                    if math.isfinite(value):
                        self._non_finite_inputs.pop(name, None)
                    else:
                        self._non_finite_inputs[name] = None

    def set_integer(self, vrs, values):
        self._set(Integer, vrs, values)

    def set_boolean(self, vrs, values):
        self._set(Boolean, vrs, values)

    def set_string(self, vrs, values):
        self._set(String, vrs, values)

    def _get(self, kind, vrs, fallback):
        """The values of ``vrs``, all of type ``kind``; on a failure the FMU breaks (see above)."""
        getters = self._accessors[kind][0]
        try:
            return [getters[vr]() for vr in vrs]
        except Exception as error:  # noqa: BLE001
            self._break(f"reading {kind.__name__} variables {list(vrs)}",
                        _unknown_reference(error, kind, getters, vrs))
            return [fallback] * len(vrs)

    def _set(self, kind, vrs, values):
        """Set ``vrs`` of type ``kind``; True when done, else the FMU breaks (see above)."""
        setters = self._accessors[kind][1]
        try:
            for vr, value in zip(vrs, values):
                setters[vr](value)
            self.changed()
            return True
        except Exception as error:  # noqa: BLE001
            return self._break(f"setting {kind.__name__} variables {list(vrs)}",
                               _unknown_reference(error, kind, setters, vrs))

    def _far_parameters(self) -> list:
        """Real parameters a million times (or more) away from their start value, as text."""
        far = []
        for name, info in self._info.items():
            value = getattr(self, name, None)
            if not info.default or not isinstance(value, float) or not value:  # zero: often physical (no friction)
                continue
            if not 1e-6 <= abs(value / info.default) <= 1e6:
                unit = f" {info.unit}" if info.unit not in (None, "1") else ""
                far.append(f"{name} = {value:g}{unit} (start value {info.default:g})")
        return far

    def _check_parameters(self):
        """The first parameter outside its range, as a sentence, or None."""
        self._parameters_changed = False
        for variable in self.vars.values():
            if variable.causality != Fmi2Causality.parameter:
                continue
            info = self._info[variable.name]
            value = variable.getter()
            unit = f" {info.unit}" if info.unit not in (None, "1") else ""
            where = f"parameter {variable.name} = {value}{unit}"
            if isinstance(value, str):
                continue
            if isinstance(value, float) and not math.isfinite(value):
                return f"{where} is not finite; it is the {variable.description}"
            if info.selector is not None and not info.minimum <= value <= info.maximum:
                offered = ", ".join(f"{v} ({info.selector.items[v][0]})"
                                    for v in range(int(info.minimum), int(info.maximum) + 1))
                return f"{where} is not a {info.selector.name} this FMU offers: {offered}"
            for violated, rule in ((info.above is not None and not value > info.above, f"> {info.above}"),
                                   (info.minimum is not None and value < info.minimum, f">= {info.minimum}"),
                                   (info.maximum is not None and value > info.maximum, f"<= {info.maximum}")):
                if violated:
                    return f"{where} is out of range: it must be {rule} for the {variable.description}"
        return None

    # --- FMU state (rollback) ----------------------------------------------------

    def _get_fmu_state(self):
        state = {}
        self._guarded("getting the FMU state", self._snapshot, state)
        return state

    def _snapshot(self, state):
        state.update(super()._get_fmu_state())
        for name in self.internal_state + ("_parameters_changed", "_parameter_problem", "_non_finite_inputs"):
            state[name] = copy.deepcopy(getattr(self, name))

    def _set_fmu_state(self, state):
        self._guarded("setting the FMU state", super()._set_fmu_state, copy.deepcopy(state))
        self.changed()

    # --- modelDescription ------------------------------------------------------------

    def to_xml(self, model_options=dict()):
        root = super().to_xml(model_options)
        used_units, selectors = set(), {}
        for element in root.find("ModelVariables"):
            info = self._info[element.get("name")]
            typed = element[0]
            if typed.tag == "Real" and typed.get("start") is not None:  # pythonfmu's 16 digits do not round-trip
                typed.set("start", _number(float(getattr(self, element.get("name")))))
            if info.selector is not None:
                typed.tag = "Enumeration"
                typed.set("declaredType", info.selector.name)
                selectors[info.selector.name] = info.selector
            if info.unit is not None:
                typed.set("unit", info.unit)
                used_units.add(info.unit)
                if typed.tag == "Real" and info.unit in QUANTITIES:
                    typed.set("declaredType", QUANTITIES[info.unit])
                if info.unit in DISPLAY_UNITS:
                    typed.set("displayUnit", DISPLAY_UNITS[info.unit][0])
            lower = info.minimum if info.minimum is not None else info.above
            if lower is not None:
                typed.set("min", _number(lower))
            if info.maximum is not None:
                typed.set("max", _number(info.maximum))
        if used_units:
            root.insert(1, _unit_definitions(sorted(used_units), self.unit_definitions))
        quantities = sorted(unit for unit in used_units if unit in QUANTITIES)
        if selectors or quantities:
            root.insert(2 if used_units else 1, _type_definitions(selectors.values(), quantities))
        annotations = Element("VendorAnnotations")  # what cosim.system reads of ours
        tool = SubElement(annotations, "Tool", {"name": "org.singletrack"})
        ours = SubElement(tool, "FMU", {"honoursDeclaredStarts": "true",  # see _declared_start_values
                                        "realTime": str(self.real_time).lower()})
        for requirement in self.algorithm_requirements:  # inside FMU: the schema allows a Tool one element
            SubElement(ours, "Requires", {"parameter": requirement.parameter, "value": str(requirement.value),
                                          "algorithm": requirement.algorithm, "reason": requirement.reason})
        root.insert(list(root).index(root.find("ModelVariables")), annotations)
        root.remove(root.find("ModelStructure"))
        root.append(self._model_structure())
        return root

    def _model_structure(self):
        index = {variable.name: position + 1 for position, variable in enumerate(self.vars.values())}
        structure = Element("ModelStructure")
        outputs = SubElement(structure, "Outputs")
        initial_unknowns = []
        for variable in self.vars.values():
            if variable.causality != Fmi2Causality.output:
                continue
            dependencies = [index[name] for name in self._info[variable.name].depends_on]
            attributes = {"index": str(index[variable.name]),
                          "dependencies": " ".join(map(str, sorted(dependencies)))}
            if dependencies:
                attributes["dependenciesKind"] = " ".join(["dependent"] * len(dependencies))
            SubElement(outputs, "Unknown", attributes)
            if variable.initial == Fmi2Initial.calculated:
                initial_unknowns.append(index[variable.name])
        if initial_unknowns:
            node = SubElement(structure, "InitialUnknowns")
            for position in initial_unknowns:
                SubElement(node, "Unknown", {"index": str(position)})
        return structure


def _declared_start_values(resources) -> dict:
    """The start values in the FMU's modelDescription (beside ``resources``), name -> (its
    type's element, text): the values the FMU starts from (an SSP package's copy of an FMU may
    declare others than its build did). Nothing while the FMU is being built."""
    from pathlib import Path
    from xml.etree import ElementTree
    path = Path(resources or ".").parent / "modelDescription.xml"
    if resources is None or not path.is_file():
        return {}
    return {variable.get("name"): (variable[0].tag, variable[0].get("start")) for variable in
            ElementTree.parse(path).getroot().iterfind("ModelVariables/ScalarVariable")
            if len(variable) and variable[0].get("start") is not None}


def _parsed(kind: str, text: str):
    """A start value's text as its FMI 2.0 type ``kind`` says (ValueError if it is not one)."""
    if kind == "Boolean":
        literal = text.strip().lower()
        if literal not in ("true", "1", "false", "0"):
            raise ValueError(text)
        return literal in ("true", "1")
    return {"Real": float, "Integer": int, "Enumeration": int}.get(kind, str)(text)


def _first_non_finite(named_getters):
    """The name of the first getter whose value is NaN or Inf, or None (one sum when all are finite)."""
    total = 0.0
    for _, getter in named_getters:
        total += getter()
    if math.isfinite(total):
        return None
    return next((name for name, getter in named_getters if not math.isfinite(getter())), None)


def _unknown_reference(error, kind, accessors, vrs):
    """The failure as the sentence it means when one of ``vrs`` has no accessor of ``kind``
    (the importer's mistake), else as it was (the FMU's own)."""
    missing = next((vr for vr in vrs if vr not in accessors), None)
    if missing is not None:
        return TypeError(f"value reference {missing} is not a {kind.__name__} variable with that access")
    return error


def _number(value):
    return repr(value) if isinstance(value, float) else str(value)  # the shortest text that reads back exactly


def _unit_definitions(names, units: dict):
    definitions = Element("UnitDefinitions")
    for name in names:
        unit = SubElement(definitions, "Unit", {"name": name})
        SubElement(unit, "BaseUnit", {key: _number(value) for key, value in units[name].items()})
        if name in DISPLAY_UNITS:
            display, factor = DISPLAY_UNITS[name]
            SubElement(unit, "DisplayUnit", {"name": display, "factor": _number(factor)})
    return definitions


def _type_definitions(selectors, units):
    """The SimpleTypes: each selector's Enumeration, each unit's quantity (a Real)."""
    definitions = Element("TypeDefinitions")
    for unit in units:
        simple = SubElement(definitions, "SimpleType", {"name": QUANTITIES[unit]})
        real = SubElement(simple, "Real", {"quantity": QUANTITIES[unit], "unit": unit})
        if unit in DISPLAY_UNITS:
            real.set("displayUnit", DISPLAY_UNITS[unit][0])
    for selector in selectors:
        simple = SubElement(definitions, "SimpleType", {"name": selector.name, "description": selector.description})
        enumeration = SubElement(simple, "Enumeration")
        for value, (name, description) in enumerate(selector.items):
            SubElement(enumeration, "Item", {"name": name, "value": str(value), "description": description})
    return definitions
