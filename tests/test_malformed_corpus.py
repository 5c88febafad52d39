"""A generated corpus of malformed scenarios and command lines: each is refused by
`singletrack validate` and by `singletrack run` with the same single line, which names the
file (or the option) and a place in it; no traceback, nothing run.

The cases are made from one valid scenario by mutation: bytes and YAML structure (encodings,
nesting, aliases, keys), then every section of the schema with values of the wrong type,
out of range, or naming what does not exist, then the command line's options."""

import copy
import re

import pytest
import yaml

from helpers import cli

VALID = {
    "components": {"motor": {"fmu": "DCMotor", "parameters": {"n_motors": 2}, "start": {"U": 1.0}},
                   "body": {"fmu": "ReactionWheelBody", "start": {"phi_B": 0.1}},
                   "gyro": {"fmu": "GyroSensor", "parameters": {"seed": 3}}},
    "connections": ["motor.tau -> body.tau", "body.omega_rel -> motor.omega", "body.omega_B -> gyro.omega"],
    "inputs": {"body.tau_ext": {"signal": "step", "time": 0.005, "before": 0.0, "after": 0.01}},
    "events": [{"time": 0.005, "set": {"motor.U": 2.0}}],
    "experiment": {"stop": 0.01, "step": 0.001},
    "record": {"variables": ["body.phi_B", "motor.tau"]},
    "plots": [{"title": "lean", "file": "lean.png", "signals": ["body.phi_B"]}],
    "fail_if": {"abs(body.phi_B) > 1.5": "it fell"},
}
TEXT = yaml.safe_dump(VALID, sort_keys=False)


def _set(path: str, value):
    """A mutation: the scenario with the value at a dotted path (``-`` deletes it)."""
    def mutate(document):
        node, keys = document, path.split("/")
        for key in keys[:-1]:
            node = node[int(key)] if isinstance(node, list) else node.setdefault(key, {})
        last = int(keys[-1]) if isinstance(node, list) else keys[-1]
        if value == "-":
            del node[last]
        else:
            node[last] = value
        return document
    return mutate


RAW = {  # file contents as bytes
    "not utf-8": b"description: caf\xe9\n" + TEXT.encode(),
    "utf-16": TEXT.encode("utf-16"),
    "binary": bytes(range(256)) * 4,
    "empty": b"",
    "only a comment": b"# nothing\n",
    "a list": b"- a\n- b\n",
    "a number": b"42\n",
    "unclosed bracket": TEXT.replace("[", "[", 1).encode() + b"x: [1, 2\n",
    "tab indent": TEXT.replace("  motor:", "\tmotor:", 1).encode(),
    "bad indent": TEXT.replace("    fmu: DCMotor", "      fmu: DCMotor\n   x: 1", 1).encode(),
    "duplicate key": TEXT.encode() + b"experiment: {stop: 1.0, step: 0.001}\n",
    "deep nesting": b"description: " + b"[" * 3000 + b"]" * 3000 + b"\n" + TEXT.encode(),
    "nesting 100": b"description: " + b"[" * 100 + b"]" * 100 + b"\n" + TEXT.encode(),
    "alias bomb": (b"a: &a [" + b",".join([b"x"] * 20) + b"]\nb: &b [" + b",".join([b"*a"] * 20)
                   + b"]\nc: &c [" + b",".join([b"*b"] * 20) + b"]\nd: &d [" + b",".join([b"*c"] * 20)
                   + b"]\ndescription: [" + b",".join([b"*d"] * 20) + b"]\n" + TEXT.encode()),
    "complex key": TEXT.encode() + b"? [a, b]\n: 1\n",
    "mapping key": TEXT.encode() + b"? {a: 1}\n: 1\n",
    "integer component": TEXT.replace("  gyro:", "  7:", 1).encode(),
    "boolean key": TEXT.replace("  gyro:", "  on:", 1).encode(),
    "null key": TEXT.replace("  gyro:", "  ~:", 1).encode(),
    "python tag": TEXT.encode() + b"x: !!python/object/apply:os.system [ls]\n",
    "unknown tag": TEXT.encode() + b"x: !secret 1\n",
    "too large": b"description: '" + b"x" * (10 * 2 ** 20) + b"'\n" + TEXT.encode(),
    "number as text": TEXT.replace("stop: 0.01", "stop: 1e-2").encode(),
    "include missing": b"include: nowhere.yaml\n" + TEXT.encode(),
    "include folder": b"include: .\n" + TEXT.encode(),
    "include itself": b"include: scenario.yaml\n" + TEXT.encode(),
    "include a number": b"include: [3]\n" + TEXT.encode(),
    "umlaut component": TEXT.replace("  gyro:", "  k\u00f6rper:", 1).encode(),
}

MUTATIONS = {  # the valid scenario changed in one place
    "no components": _set("components", "-"),
    "empty components": _set("components", {}),
    "components a list": _set("components", ["motor"]),
    "component name with dash": _set("components/my-motor", {"fmu": "DCMotor"}),
    "component name digit first": _set("components/1motor", {"fmu": "DCMotor"}),
    "unknown fmu": _set("components/motor/fmu", "NoSuchFmu"),
    "fmu a number": _set("components/motor/fmu", 3),
    "fmu empty": _set("components/motor/fmu", ""),
    "fmu a missing file": _set("components/motor/fmu", "missing/Thing.fmu"),
    "no fmu": _set("components/gyro/fmu", "-"),
    "unknown component key": _set("components/motor/colour", "red"),
    "unknown parameter": _set("components/motor/parameters/Rx", 1.0),
    "parameter wrong type": _set("components/motor/parameters/R", "five"),
    "parameter a list": _set("components/motor/parameters/R", [1, 2]),
    "parameter nan": _set("components/motor/parameters/R", float("nan")),
    "parameter out of the fmu's range": _set("components/motor/parameters/R", -5.0),
    "parameter the fmu refuses": _set("components/body/parameters/J_B", 0.0),
    "integer parameter a fraction": _set("components/motor/parameters/n_motors", 1.5),
    "integer parameter huge": _set("components/gyro/parameters/seed", 10 ** 30),
    "boolean parameter a number": _set("components/body/parameters/ground_contact", 2),
    "enumeration unknown item": _set("components/motor/parameters/torque_law", "magic"),
    "start of an output": _set("components/body/start/omega_rel", 1.0),
    "start of an unknown variable": _set("components/body/start/lean", 1.0),
    "step multiple zero": _set("components/gyro/step_multiple", 0),
    "step multiple fraction": _set("components/gyro/step_multiple", 2.5),
    "connections not a list": _set("connections", "motor.tau -> body.tau"),
    "connection without arrow": _set("connections/0", "motor.tau body.tau"),
    "connection unknown component": _set("connections/0", "wheel.tau -> body.tau"),
    "connection unknown variable": _set("connections/0", "motor.torque -> body.tau"),
    "connection from an input": _set("connections/0", "motor.U -> body.tau"),
    "connection into an output": _set("connections/0", "motor.tau -> body.omega_B"),
    "connection fed twice": _set("connections/2", "motor.tau -> body.tau"),
    "connection unit mismatch": _set("connections/0", "motor.i -> body.tau"),
    "connection mapping without to": _set("connections/0", {"from": "motor.tau"}),
    "connection gain text": _set("connections/0", {"from": "motor.tau", "to": "body.tau", "gain": "x"}),
    "connection unknown key": _set("connections/0", {"from": "motor.tau", "to": "body.tau", "scale": 2}),
    "no experiment": _set("experiment", "-"),
    "no stop": _set("experiment/stop", "-"),
    "no step": _set("experiment/step", "-"),
    "stop text": _set("experiment/stop", "ten"),
    "stop before start": _set("experiment/stop", -1.0),
    "stop equal start": _set("experiment/stop", 0.0),
    "stop nan": _set("experiment/stop", float("nan")),
    "stop inf": _set("experiment/stop", float("inf")),
    "stop huge": _set("experiment/stop", 1e300),
    "start nan": _set("experiment/start", float("nan")),
    "step zero": _set("experiment/step", 0.0),
    "step negative": _set("experiment/step", -0.001),
    "step nan": _set("experiment/step", float("nan")),
    "step inf": _set("experiment/step", float("inf")),
    "step tiny": _set("experiment/step", 1e-300),
    "step not dividing": _set("experiment/step", 0.003),
    "unknown experiment key": _set("experiment/tolerance", 1e-6),
    "overrun unknown": _set("experiment/overrun", "ignore"),
    "max missed above one": _set("experiment/max_missed_deadlines", 2),
    "algorithm unknown": _set("algorithm", "newton"),
    "algorithm a number": _set("algorithm", 3),
    "loop tolerance zero": _set("algorithm", {"name": "jacobi", "loop_tolerance": 0}),
    "max iterations zero": _set("algorithm", {"name": "jacobi", "max_iterations": 0}),
    "input of an unknown variable": _set("inputs/body.lean", {"signal": "constant", "value": 1}),
    "input on an output": _set("inputs/body.omega_B", {"signal": "constant", "value": 1}),
    "input on a connected input": _set("inputs/body.tau", {"signal": "constant", "value": 1}),
    "input unknown signal": _set("inputs/body.tau_ext", {"signal": "square"}),
    "input missing option": _set("inputs/body.tau_ext", {"signal": "sine", "amplitude": 1.0}),
    "input missing table": _set("inputs/body.tau_ext", {"signal": "table", "file": "none.csv"}),
    "input name without dot": _set("inputs/tau_ext", {"signal": "constant", "value": 1}),
    "events not a list": _set("events", {"time": 1}),
    "event without set": _set("events/0", {"time": 0.005}),
    "event time text": _set("events/0/time", "soon"),
    "event before start": _set("events/0/time", -1.0),
    "event after stop": _set("events/0/time", 5.0),
    "event time nan": _set("events/0/time", float("nan")),
    "event sets an output": _set("events/0/set", {"body.omega_B": 1.0}),
    "event sets a fixed parameter": _set("events/0/set", {"motor.n_motors": 1}),
    "event sets a connected input": _set("events/0/set", {"body.tau": 1.0}),
    "event sets an unknown variable": _set("events/0/set", {"body.lean": 1.0}),
    "event sets text": _set("events/0/set", {"motor.U": "high"}),
    "record unknown variable": _set("record/variables", ["body.lean"]),
    "record unknown component": _set("record/variables", ["wheel.phi"]),
    "record a name without dot": _set("record/variables", ["phi_B"]),
    "record decimation zero": _set("record/decimation", 0),
    "record decimation fraction": _set("record/decimation", 1.5),
    "record mat text": _set("record/mat", "yes please"),
    "plot without signals": _set("plots/0/signals", "-"),
    "plot bad file name": _set("plots/0/file", "lean.pdf"),
    "plot unknown signal": _set("plots/0/signals", ["body.lean"]),
    "fail_if not a mapping": _set("fail_if", ["body.phi_B"]),
    "fail_if bad operator": _set("fail_if", {"body.phi_B >> 1": "x"}),
    "fail_if on a parameter": _set("fail_if", {"body.J_B": "x"}),
    "fail_if on an unknown output": _set("fail_if", {"body.lean > 1": "x"}),
    "fail_if threshold nan": _set("fail_if", {"body.phi_B > nan": "x"}),
    "fail_if empty reason": _set("fail_if", {"body.phi_B > 1": ""}),
    "unknown top-level key": _set("solver", "cvode"),
    "description a number": _set("description", 3),
}

OPTIONS = {  # the valid scenario, a bad command line
    "set without equals": ["--set", "body.phi_B"],
    "set without dot": ["--set", "phi_B=0.1"],
    "set unknown component": ["--set", "wheel.phi_B=0.1"],
    "set unknown variable": ["--set", "body.lean=0.1"],
    "set an output": ["--set", "body.omega_rel=1"],
    "set real as text": ["--set", "body.J_B=heavy"],
    "set real as boolean": ["--set", "body.J_B=true"],
    "set boolean as 2": ["--set", "body.held=2"],
    "set integer as fraction": ["--set", "gyro.seed=1.5"],
    "set integer huge": ["--set", "gyro.seed=1000000000000000000000"],
    "set enumeration unknown": ["--set", "motor.torque_law=magic"],
    "stop time inf": ["--stop-time", "inf"],
    "stop time nan": ["--stop-time", "nan"],
    "stop time negative": ["--stop-time", "-1"],
}


def _cases():
    for name, data in RAW.items():
        yield pytest.param(data, [], id=f"raw: {name}")
    for name, mutate in MUTATIONS.items():
        yield pytest.param(yaml.safe_dump(mutate(copy.deepcopy(VALID)), sort_keys=False).encode(), [],
                           id=f"schema: {name}")
    for name, options in OPTIONS.items():
        yield pytest.param(TEXT.encode(), options, id=f"option: {name}")


def test_the_corpus_is_large_and_the_valid_scenario_runs(tmp_path):
    assert len(RAW) + len(MUTATIONS) + len(OPTIONS) >= 100
    path = tmp_path / "scenario.yaml"
    path.write_text(TEXT)
    code, _, err = cli("run", path, "-o", tmp_path / "out", "--no-plots")
    assert code == 0, err


@pytest.mark.parametrize("data, options", list(_cases()))
def test_a_malformed_input_is_one_line_from_validate_and_run_alike(tmp_path, data, options):
    """A bad file: validate and run refuse it with the same line, naming the file. A bad
    command line (the file is valid): run refuses it in one line naming the option."""
    path = tmp_path / "scenario.yaml"
    path.write_bytes(data)
    commands = [("run", [*options, "-o", tmp_path / "out", "--no-plots"])]
    if not options:
        commands.insert(0, ("validate", []))
    lines = []
    for command, arguments in commands:
        code, _, err = cli(command, path, *arguments)
        said = [line for line in err.splitlines() if not line.startswith("warning:")]
        assert code == 1 and len(said) == 1 and said[0].startswith("singletrack: "), (command, code, err)
        assert not re.search(r"\b[A-Z]\w*(Error|Exception)\b|Traceback", said[0]), said[0]
        assert str(path) in said[0] or (options and re.search(r"\bset\b|stop", said[0])), said[0]
        lines.append(said[0])
    csv = tmp_path / "out" / "result.csv"
    assert not csv.exists() or len(csv.read_text().splitlines()) == 1, "nothing ran"
    assert len(set(lines)) == 1, "validate and run refuse alike"
