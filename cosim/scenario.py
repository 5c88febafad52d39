"""Scenarios, from a YAML file or a mapping of the same schema: read YAML safely, keep every
key's file and line, merge includes, check the structure against the shipped JSON Schema,
and turn it into plain data. Errors name the file and line of a file's key, or the key
path of a mapping's.

What needs the FMUs themselves (variables, causality, types, units) is checked in
:mod:`cosim.system`.
"""

import copy
import json
import math
import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import jsonschema
import yaml

from .errors import UserError

SCHEMA = json.loads(resources.files("cosim").joinpath("schema/scenario.schema.json").read_text())
ALGORITHMS = ("gauss-seidel", "jacobi")


class ScenarioError(UserError):
    """A scenario is refused; the message names the file, line, key and the fix."""


@dataclass(frozen=True)
class Where:
    """A place in a scenario file."""

    file: Path
    line: int | None
    key: str

    def __str__(self):
        if self.file is None:  # a mapping: the key path says where
            return self.key
        line = f":{self.line}" if self.line else ""
        return f"{self.file}{line}: {self.key}"


class Mapping(dict):
    """A YAML mapping that remembers the (file, line) where each key was written."""

    def __init__(self, *args, file=None, line=None, **kwargs):
        super().__init__(*args, **kwargs)
        self.file, self.line = file, line
        self.key_lines: dict = {}


class Sequence(list):
    """A YAML list that remembers the (file, line) where each item was written."""

    def __init__(self, *args, file=None, line=None):
        super().__init__(*args)
        self.file, self.line = file, line
        self.item_lines: list = []


def _loader_for(path: Path):
    class Loader(yaml.SafeLoader):
        """Safe YAML (no code, no tags) with line numbers."""

    def mapping(loader, node):
        result = Mapping(file=path, line=node.start_mark.line + 1)
        for key_node, value_node in node.value:
            key = loader.construct_object(key_node, deep=True) if isinstance(key_node, yaml.ScalarNode) else None
            if not isinstance(key, str):
                raise ScenarioError(f"{path}:{key_node.start_mark.line + 1}: a key must be text, not "
                                    f"{'a list or mapping' if key is None else repr(key)}; write it in quotes")
            if key in result:
                raise ScenarioError(f"{path}:{key_node.start_mark.line + 1}: {key}: the key is given "
                                    f"twice; keep one")
            result[key] = loader.construct_object(value_node, deep=True)
            result.key_lines[key] = (path, key_node.start_mark.line + 1)
        return result

    def sequence(loader, node):
        result = Sequence(file=path, line=node.start_mark.line + 1)
        for item in node.value:
            result.append(loader.construct_object(item, deep=True))
            result.item_lines.append((path, item.start_mark.line + 1))
        return result

    Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, mapping)
    Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, sequence)
    return Loader


MAX_STEPS = 10 ** 9  # macro steps of a run (about nine hours at 30 us a step)
MAX_BYTES = 10 * 2 ** 20  # a scenario file's size (tables belong in CSV files)
MAX_DEPTH = 64  # nesting of mappings and lists
MAX_VALUES = 100_000  # values with aliases expanded (a YAML alias bomb expands to billions)


def read_yaml(path: Path):
    """One YAML file as Mapping/Sequence trees; a clear error if it is missing, too large,
    not UTF-8, not YAML, nested too deeply or expanding to too many values."""
    try:
        with path.open("rb") as file:
            data = file.read(MAX_BYTES + 1)
    except OSError as error:
        raise ScenarioError(f"{path}: cannot read the scenario: {error.strerror}") from None
    if len(data) > MAX_BYTES:
        raise ScenarioError(f"{path}: larger than {MAX_BYTES // 2 ** 20} MB; a scenario is at most that "
                            f"(put long tables in CSV files)")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ScenarioError(f"{path}: not UTF-8 text (byte 0x{data[error.start]:02x} at offset {error.start}); "
                            f"save the file as UTF-8") from None
    loader = _loader_for(path)(text)
    try:
        node = loader.get_single_node()
        _check_size(path, node)
        document = loader.construct_document(node) if node is not None else None
    except RecursionError:
        raise ScenarioError(f"{path}: nested deeper than {MAX_DEPTH} levels; flatten it") from None
    except yaml.MarkedYAMLError as error:
        mark = error.problem_mark
        line = f":{mark.line + 1}" if mark else ""
        raise ScenarioError(f"{path}{line}: not valid YAML: {error.problem}; fix the syntax") from None
    except yaml.YAMLError as error:
        raise ScenarioError(f"{path}: not valid YAML: {error}") from None
    finally:
        loader.dispose()
    if not isinstance(document, Mapping):
        raise ScenarioError(f"{path}: a scenario is a YAML mapping with components and experiment; "
                            f"this file holds a {type(document).__name__}")
    return document


def _check_size(path: Path, root):
    """Refuse nesting beyond MAX_DEPTH and more than MAX_VALUES values with aliases expanded
    (each node's expanded size counted once)."""
    sizes: dict = {}

    def size(node, depth):
        if id(node) in sizes:
            return sizes[id(node)]
        if depth > MAX_DEPTH:
            raise ScenarioError(f"{path}:{node.start_mark.line + 1}: nested deeper than {MAX_DEPTH} levels; "
                                f"flatten it")
        children = [v for pair in node.value for v in pair] if isinstance(node, yaml.MappingNode) else \
            node.value if isinstance(node, yaml.SequenceNode) else []
        total = 1 + sum(size(child, depth + 1) for child in children)
        if total > MAX_VALUES:
            raise ScenarioError(f"{path}:{node.start_mark.line + 1}: expands to more than {MAX_VALUES} values "
                                f"(through its aliases); a scenario is smaller")
        sizes[id(node)] = total
        return total
    if root is not None:
        size(root, 0)


def load_document(path: Path, _seen=()):
    """The scenario file with its includes merged under it (includes first, this file wins)."""
    path = Path(path).resolve()
    return _with_includes(read_yaml(path), path.parent, path, _seen)


def _with_includes(document, folder: Path, path: Path | None, seen=()):
    """``document`` merged over the files it includes (relative to ``folder``)."""
    includes = document.pop("include", [])
    place = where(document, "include", "include")
    document.key_lines.pop("include", None)
    merged = Mapping(file=document.file, line=document.line)
    for name in [includes] if isinstance(includes, str) else includes:
        if not isinstance(name, str):
            raise ScenarioError(f"{place}: give file names (strings)")
        target = (folder / name).resolve()
        if target in seen or target == path:
            raise ScenarioError(f"{place}: {name} includes itself; remove the cycle")
        if target.is_dir():
            raise ScenarioError(f"{place}: {name} is a folder ({target}); include a scenario file")
        if not target.is_file():
            raise ScenarioError(f"{place}: {name} does not exist (looked for {target}); "
                                f"fix the path, relative to {folder}")
        merged = merge(merged, load_document(target, seen + ((path,) if path else ())))
    return merge(merged, document)


def as_document(value):
    """A mapping given in Python as the trees a file is read into (no file, no lines);
    numpy arrays and scalars become lists and Python numbers, tuples lists."""
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):  # numpy
        value = value.tolist()
    if isinstance(value, dict):
        tree = Mapping(file=None, line=None)
        for name, item in value.items():
            tree[name] = as_document(item)
        return tree
    if isinstance(value, (list, tuple)):
        return Sequence([as_document(item) for item in value], file=None, line=None)
    if isinstance(value, Path):
        return str(value)
    return value


def merge(base, override):
    """Mappings merge key by key, lists append, anything else is replaced by ``override``."""
    if isinstance(base, Mapping) and isinstance(override, Mapping):
        result = Mapping(base, file=override.file, line=override.line)
        result.key_lines = {**base.key_lines, **override.key_lines}
        for key, value in override.items():
            result[key] = merge(base[key], value) if key in base else value
        return result
    if isinstance(base, Sequence) and isinstance(override, Sequence):
        result = Sequence(base + override, file=override.file, line=override.line)
        result.item_lines = base.item_lines + override.item_lines
        return result
    return override


def where(node, key, path_text: str) -> Where:
    """The file and line of ``node[key]`` (a key of a mapping or an index of a list)."""
    origin = None
    if isinstance(node, Mapping):
        origin = node.key_lines.get(key)
    elif isinstance(node, Sequence) and isinstance(key, int) and key < len(node.item_lines):
        origin = node.item_lines[key]
    if origin is None:
        origin = (getattr(node, "file", None), getattr(node, "line", None))
    return Where(origin[0], origin[1], path_text)


def _filling_defaults(validator_class):
    """A validator that also writes the schema's defaults into the document it checks: the
    schema is the one home of a scenario's defaults."""
    check_properties = validator_class.VALIDATORS["properties"]

    def properties(validator, declared, instance, schema):
        if isinstance(instance, dict):
            for name, subschema in declared.items():
                if isinstance(subschema, dict) and "default" in subschema and name not in instance:
                    instance[name] = copy.deepcopy(subschema["default"])
        yield from check_properties(validator, declared, instance, schema)
    return jsonschema.validators.extend(validator_class, {"properties": properties})


_Validator = _filling_defaults(jsonschema.Draft202012Validator)


def check_structure(document):
    """Check ``document`` against the JSON Schema, filling in its defaults; raise the first
    problem as one line. An algorithm given by name becomes a mapping with that name."""
    if isinstance(document.get("algorithm"), str):
        named = Mapping({"name": document["algorithm"]}, file=document.file, line=document.line)
        named.key_lines["name"] = document.key_lines.get("algorithm")
        document["algorithm"] = named
    validator = _Validator(SCHEMA)
    errors = sorted(validator.iter_errors(document), key=lambda e: (len(e.absolute_path), list(map(str, e.absolute_path))))
    if not errors:
        return
    error = _most_specific(errors[0])
    node, parent, key = document, None, None
    for step in error.absolute_path:
        parent, key, node = node, step, node[step]
    path_text = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in error.absolute_path).lstrip(".") \
        or "(top level)"
    place = where(parent, key, path_text) if parent is not None else Where(document.file, None, path_text)
    if place.file is None and path_text == "(top level)":
        place = Where(None, None, "scenario")
    raise ScenarioError(f"{place}: {_explain(error)}")


_EXPONENT_AS_TEXT = re.compile(r"^([-+]?\d+)(\.\d*)?[eE]([-+]?)(\d+)$")  # 1e-3: a string to YAML 1.1


def _most_specific(error):
    """For anyOf/allOf failures, the deepest sub-error explains best."""
    while error.context:
        error = max(error.context, key=lambda e: len(e.absolute_path))
    return error


def _explain(error) -> str:
    kind, value = error.validator, error.instance
    if kind == "required":
        missing = error.message.split("'")[1]
        return f"missing key '{missing}'; add it (see cosim/schema/scenario.schema.json)"
    if kind == "additionalProperties":
        allowed = sorted(error.schema.get("properties", {}))
        extra = sorted(set(value) - set(allowed))
        hint = f"allowed: {', '.join(allowed)}" if allowed else "remove it"
        return f"unknown key '{extra[0] if extra else '?'}'; {hint}"
    if kind == "type":
        expected = error.validator_value
        if expected == "integer" and isinstance(value, float):
            return f"{value} must be a whole number"
        number = _EXPONENT_AS_TEXT.match(value) if "number" in expected and isinstance(value, str) else None
        if number:
            whole, fraction, sign, exponent = number.groups()
            return (f"'{value}' is text to YAML, which wants a dot and a sign in a number with an exponent: "
                    f"write {whole}{fraction or '.0'}e{sign or '+'}{exponent}")
        return f"{value!r} must be {' or '.join(expected) if isinstance(expected, list) else expected}"
    if kind == "enum":
        return f"{value!r} must be one of {', '.join(map(str, error.validator_value))}"
    if kind in ("exclusiveMinimum", "minimum", "maximum"):
        symbol = {"exclusiveMinimum": ">", "minimum": ">=", "maximum": "<="}[kind]
        return f"{value} must be {symbol} {error.validator_value}"
    if kind == "pattern":
        pattern = error.validator_value
        if "->" in pattern:
            return f"'{value}' must read 'component.output -> component.input'"
        if "\\." in pattern and pattern.startswith("^[A-Za-z_]"):
            return f"'{value}' must name a variable as 'component.variable'"
        if pattern.endswith("\\.png$"):
            return f"'{value}' must be a file name ending in .png"
        if pattern.startswith("^[A-Za-z_]"):
            return f"'{value}' must start with a letter or '_', then letters, digits or '_'"
        return f"'{value}' may hold only letters, digits, '_', '.' and '-'"
    if kind in ("minProperties", "minItems"):
        return "must not be empty"
    return error.message


# --- the scenario as plain data -------------------------------------------------------------


@dataclass
class ComponentSpec:
    name: str
    fmu: str
    parameters: dict
    start: dict
    step_multiple: int
    where: Where
    value_lines: dict = field(default_factory=dict)  # variable -> Where of its value


@dataclass
class ConnectionSpec:
    source: tuple  # (component, variable)
    target: tuple
    gain: float
    offset: float
    where: Where
    transformed: bool = False  # gain or offset given: the user's conversion, taken as it is
    convert_units: bool = False  # convert by the FMUs' unit definitions


@dataclass
class SignalSpec:
    target: tuple
    options: dict
    where: Where


@dataclass
class EventSpec:
    time: float
    values: dict  # (component, variable) -> value
    where: Where


@dataclass
class FailCondition:
    """``fail_if``'s condition on an output, which fails the run for ``reason`` when it holds."""
    target: tuple
    text: str  # as written
    reason: str
    where: Where
    compare: str | None = None  # < <= > >=; None: the value itself (true, non-zero)
    threshold: float = 0.0
    absolute: bool = False

    def expression(self, value: str) -> str:
        """The condition as Python source, ``value`` naming the output's value."""
        if self.compare is None:
            return value
        return f"{f'abs({value})' if self.absolute else value} {self.compare} {self.threshold!r}"


@dataclass
class PlotSpec:
    title: str
    file: str
    signals: list
    x: tuple | None
    where: Where
    reference: dict | None = None  # the commanded path of a trajectory: {"circle": {"center", "radius"}}


@dataclass
class Scenario:
    path: Path | None  # the file, None for a mapping
    folder: Path  # what relative paths (FMUs, tables, includes) are relative to
    name: str  # the file's stem, or the mapping's ``name`` (default "scenario")
    description: str
    components: dict  # name -> ComponentSpec, in file order
    connections: list
    start: float
    stop: float
    step: float
    algorithm: str
    loop_tolerance: float
    max_iterations: int
    inputs: list
    events: list
    fail_if: list  # FailCondition
    record: list | None  # None: every output
    decimation: int
    mat: bool  # also write result.mat
    plots: list
    document: dict  # the merged document, for the run summary
    overrun: str  # real-time runs: what a missed deadline does
    max_missed_deadlines: float  # real-time runs: the share of steps that may miss theirs
    until_interrupted: bool = False  # no stop time (stop inf): the run makes up to MAX_STEPS, until stopped

    @property
    def steps(self) -> int:
        return MAX_STEPS if self.until_interrupted else round((self.stop - self.start) / self.step)

    @property
    def origin(self) -> str:
        """Where the scenario came from, for messages: its file or its name."""
        return str(self.path) if self.path else f"scenario '{self.name}'"


def split_path(text: str) -> tuple:
    """'component.variable' -> ('component', 'variable'); the variable may contain dots."""
    component, _, variable = text.strip().partition(".")
    return component, variable


def load_scenario(source, overrides: dict | None = None, folder: Path | None = None) -> Scenario:
    """Read, merge and check a scenario: a file, or a mapping of the same schema (whose
    relative paths are relative to ``folder``, default the working folder). ``overrides``
    may hold ``stop`` and ``algorithm``."""
    if isinstance(source, dict):
        path, folder = None, Path(folder or ".").resolve()
        document = _with_includes(as_document(source), folder, None)
    else:
        path = Path(source)
        if not path.is_file():
            raise ScenarioError(f"{path}: no such scenario file; see `singletrack run` for the shipped ones")
        document = load_document(path)
        path, folder = path.resolve(), path.resolve().parent
    check_structure(document)
    name = document.get("name", path.stem if path else "scenario")
    overrides = overrides or {}
    experiment = document["experiment"]
    start = float(experiment["start"])
    stop = float(overrides.get("stop", experiment["stop"]))
    step = float(experiment["step"])
    if overrides.get("until_interrupted"):
        stop = math.inf
    until_interrupted = stop == math.inf  # no stop time: the run goes on until it is stopped
    for key, value in (("start", start), ("stop", stop), ("step", step)):
        if not math.isfinite(value) and not (key == "stop" and until_interrupted):
            raise ScenarioError(f"{where(experiment, key, f'experiment.{key}')}: {key} {value} must be a finite "
                                f"number of seconds")
    if not stop > start:
        raise ScenarioError(f"{where(experiment, 'stop', 'experiment.stop')}: stop {stop} must be after "
                            f"start {start}")
    steps = MAX_STEPS if until_interrupted else (stop - start) / step
    if steps > MAX_STEPS:
        raise ScenarioError(f"{where(experiment, 'step', 'experiment.step')}: {steps:.3g} macro steps of {step} s "
                            f"to {stop} s; a run makes at most {MAX_STEPS:.0e} (a longer step or an earlier stop)")
    if abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
        raise ScenarioError(f"{where(experiment, 'step', 'experiment.step')}: {stop - start} s is not a "
                            f"whole number of {step} s steps; change stop or step")
    algorithm, record = document["algorithm"], document["record"]
    return Scenario(
        path=path, folder=folder, name=name,
        description=document["description"],
        components=_components(document["components"]),
        connections=_connections(document["connections"]),
        start=start, stop=stop, step=step,
        algorithm=overrides.get("algorithm", algorithm["name"]),
        loop_tolerance=float(algorithm["loop_tolerance"]), max_iterations=int(algorithm["max_iterations"]),
        inputs=[SignalSpec(split_path(key), dict(value), where(document["inputs"], key, f"inputs.{key}"))
                for key, value in document["inputs"].items()],
        events=_events(document["events"], start, float(experiment["stop"])),  # an earlier stop_time cuts them
        fail_if=[_fail_condition(text, reason, where(document["fail_if"], text, f"fail_if.{text}"))
                 for text, reason in document["fail_if"].items()],
        record=[split_path(v) for v in record["variables"]] if "variables" in record else None,
        decimation=int(record["decimation"]),
        mat=bool(record["mat"]),
        plots=_plots(document["plots"]),
        document=json.loads(json.dumps(document)),
        overrun=experiment["overrun"],
        max_missed_deadlines=float(experiment["max_missed_deadlines"]),
        until_interrupted=until_interrupted,
    )


def _components(node):
    components = {}
    for name, spec in node.items():
        place = where(node, name, f"components.{name}")
        lines = {}
        for section in ("parameters", "start"):
            for variable in spec[section]:
                lines[variable] = where(spec[section], variable, f"components.{name}.{section}.{variable}")
        components[name] = ComponentSpec(name, spec["fmu"], dict(spec["parameters"]), dict(spec["start"]),
                                         int(spec["step_multiple"]), place, lines)
    return components


def _connections(node):
    connections = []
    for index, item in enumerate(node):
        place = where(node, index, f"connections[{index}]")
        if isinstance(item, str):
            source, _, target = item.partition("->")
            item = {}
        else:
            source, target = item["from"], item["to"]
        connections.append(ConnectionSpec(split_path(source), split_path(target), float(item.get("gain", 1.0)),
                                          float(item.get("offset", 0.0)), place,
                                          transformed="gain" in item or "offset" in item,
                                          convert_units=item.get("convert_units", False)))
    return connections


def _events(node, start: float, stop: float):
    """The events, by time; each within the scenario's own experiment."""
    events = []
    for index, item in enumerate(node):
        place = where(node, index, f"events[{index}]")
        at = float(item["time"])
        if not start <= at <= stop:
            raise ScenarioError(f"{place}: time {at} is outside the experiment ({start} to {stop} s): "
                                f"it would never happen")
        events.append(EventSpec(at, {split_path(k): v for k, v in item["set"].items()}, place))
    return sorted(events, key=lambda event: event.time)


_CONDITION = re.compile(r"^\s*(abs\(\s*)?([A-Za-z_][A-Za-z0-9_]*\.[A-Za-z_][A-Za-z0-9_.\[\]]*)\s*(\))?\s*"
                        r"(?:(<=|>=|<|>)\s*(\S+))?\s*$")


def _fail_condition(text: str, reason: str, place) -> FailCondition:
    """``component.output``, or ``[abs(]component.output[)] OP number``."""
    match = _CONDITION.match(text)
    threshold = None
    if match and match[4]:
        try:
            threshold = float(match[5])
        except ValueError:
            match = None
    if not match or bool(match[1]) != bool(match[3]) or (match[1] and threshold is None) \
            or (threshold is not None and not math.isfinite(threshold)):
        raise ScenarioError(f"{place}: fail_if condition {text!r} is not 'component.output' or "
                            f"'component.output > number' (< <= > >=, abs(component.output) too)")
    if threshold is None:
        return FailCondition(split_path(match[2]), text, reason, place)
    return FailCondition(split_path(match[2]), text, reason, place, match[4], threshold, bool(match[1]))


def _plots(node):
    plots = []
    for index, item in enumerate(node):
        place = where(node, index, f"plots[{index}]")
        if "reference" in item and ("x" not in item or len(item["signals"]) != 1):
            raise ScenarioError(f"{place}: a reference path is drawn on a trajectory; give x and one signal")
        plots.append(PlotSpec(item["title"], item.get("file", f"plot_{index + 1}.png"),
                              [split_path(s) for s in item["signals"]],
                              split_path(item["x"]) if "x" in item else None,
                              place, item.get("reference")))
    return plots
