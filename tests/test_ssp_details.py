"""SSP exchange in detail, with the C test FMUs (tests/foreign) and shipped scenarios: units
with their factor and offset, Enumeration connectors, connections between types, String
values, a failed export, inline parameter values, the system's own connectors, where a
package is unpacked, and a bare .ssd checked against the schema."""

import csv
import os
import shutil
import subprocess
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd, read_ssv

import cosim
import cosim.ssp
from cosim.scenario import ScenarioError
from cosim.ssp import NS, SSC, export_ssp, import_ssp, unpacked_folder
from helpers import cosim_root, scenario_file
from crosstool import ecos_program

pytestmark = pytest.mark.crosstool

SCENARIOS = cosim_root() / "scenarios"
EXPERIMENT = {"stop": 0.1, "step": 0.01}


def _ecos(package: Path, folder: Path) -> list:
    """ecos's command-line program run on ``package`` from its parameter set 'initial': the
    rows it logs, as {'component::variable': text}."""
    result = subprocess.run([ecos_program(folder), "simulate", "--path", str(package), "--stopTime", "0.1",
                             "--stepSize", "0.01", "--parameterSet", "initial"], cwd=folder, capture_output=True,
                            text=True, timeout=120)
    assert result.returncode == 0, result.stdout[-500:] + result.stderr[-500:]
    with open(folder / f"{package.stem}.csv") as handle:
        rows = list(csv.reader(handle))
    names = [name.strip().split("[")[0] for name in rows[0]]
    return [{name: value.strip() for name, value in zip(names, row)} for row in rows[1:] if row]


def _ssd(package: Path) -> ET.Element:
    with zipfile.ZipFile(package) as archive:
        return ET.fromstring(archive.read("SystemStructure.ssd"))


def _ports(tmp_path, foreign_fmu, **start) -> Path:
    """A scenario of the Ports FMU, its inputs started from values of every type (or ``start``)."""
    return scenario_file(tmp_path, {
        "components": {"ports": {"fmu": str(foreign_fmu("ports")),
                                 "start": start or {"n_in": 3, "on_in": True, "mode_in": "fast", "label_in": "hello"}}},
        "experiment": EXPERIMENT})


def test_units_are_defined_with_their_factor_and_offset_and_converted_once(tmp_path, foreign_fmu):
    scenario = scenario_file(tmp_path, {
        "components": {"torque": {"fmu": str(foreign_fmu("torque")), "start": {"current": 2.0}},
                       "load": {"fmu": str(foreign_fmu("load"))}},
        "connections": ["torque.tau -> load.torque",  # N*m -> N.m: the same unit by definition
                        {"from": "torque.tau", "to": "load.torque_mNm", "convert_units": True},
                        {"from": "torque.angle", "to": "load.temperature", "gain": 1.0, "offset": 20.0}],
        "experiment": EXPERIMENT})
    package = export_ssp(scenario, tmp_path / "units.ssp")
    units = {unit.name: (unit.factor, unit.offset) for unit in read_ssd(str(package), validate=True).units}
    assert units["deg"] == (0.017453292519943295, 0.0) and units["mN.m"] == (0.001, 0.0)
    assert units["degC"] == (1.0, 273.15) and units["N*m"] == units["N.m"] == (1.0, 0.0)
    root = _ssd(package)
    assert {real.get("unit") for real in root.iter(f"{{{SSC}}}Real")} == set(units), "every unit a connector uses"
    connections = root.findall(".//ssd:Connection", NS)
    assert [c.get("suppressUnitConversion") for c in connections] == ["true"] * 3, "the transformation converts"
    assert connections[1].find("ssc:LinearTransformation", NS).get("factor") == "1000.0"
    ours = cosim.run(scenario, tmp_path / "ours", progress=False).data
    imported = cosim.run(package, tmp_path / "imported", progress=False).data
    for column in ours.dtype.names:
        np.testing.assert_array_equal(imported[column], ours[column], err_msg=column)
    for row in _ecos(package, tmp_path):  # ecos applies the transformations, and converts nothing twice
        at = round(float(row["time"]) / 0.01)
        for name in ("load.omega", "load.temperature_K"):
            assert float(row[name.replace(".", "::")]) == pytest.approx(ours[name][at], abs=5e-7), name
    # a package of another tool's, no conversion suppressed: SSP converts by the units first
    zipfile.ZipFile(package).extractall(tmp_path / "theirs")
    text = ET.tostring(root).decode().replace(' suppressUnitConversion="true"', "")
    (tmp_path / "theirs" / "SystemStructure.ssd").write_text(text.replace(cosim.ssp.ANNOTATION, "org.example"))
    links = cosim.ssp.scenario_source(tmp_path / "theirs" / "SystemStructure.ssd", None)[0]["connections"]
    assert links == [{"from": "torque.tau", "to": "load.torque", "convert_units": True},
                     {"from": "torque.tau", "to": "load.torque_mNm", "gain": 1e6, "offset": 0.0},  # mN.m, then x1000
                     {"from": "torque.angle", "to": "load.temperature", "gain": 1.0, "offset": 20.0}]  # rad vs K


def test_an_enumeration_connector_is_typed_by_its_definition_and_string_outputs_are_no_connectors(
        tmp_path, foreign_fmu):
    package = export_ssp(_ports(tmp_path, foreign_fmu), tmp_path / "ports.ssp")
    read_ssd(str(package), validate=True)
    root = _ssd(package)
    types = {c.get("name"): c[0] for c in root.iterfind(".//ssd:Connector", NS)}
    assert list(types) == ["n_out", "on_out", "mode_out", "speed"], "label_out, a String, is left out"
    assert types["mode_out"].tag == f"{{{SSC}}}Enumeration" and types["mode_out"].get("name") == "Mode"
    items = root.find("ssd:Enumerations/ssc:Enumeration[@name='Mode']", NS)
    assert [(i.get("name"), i.get("value")) for i in items] == [("off", "1"), ("slow", "2"), ("fast", "3")]
    ours = cosim.run(package, tmp_path / "ours", progress=False).data
    assert (ours["ports.mode_out"][-1], ours["ports.speed"][-1], ours["ports.n_out"][-1]) == (3, 9.0, 6)
    values = {p.name: (p.type, p.value) for p in read_ssv(str(package), resource="resources/ports.ssv").parameters}
    assert values == {"n_in": ("Integer", "3"), "on_in": ("Boolean", "true"), "mode_in": ("Enumeration", "fast"),
                      "label_in": ("String", "hello")}
    theirs = simulate_ssp(str(package), stop_time=0.1, step_size=0.01)  # refuses a String connector
    assert theirs["ports.mode_out"][-1] == 2, "the FMU's own start: simulate_ssp ignores parameter bindings"
    # ecos takes the Enumeration connector; it has no Enumeration variables (so no ssv:Enumeration)
    package = export_ssp(_ports(tmp_path, foreign_fmu, n_in=3, label_in="hello"), tmp_path / "ecos.ssp")
    last = _ecos(package, tmp_path)[-1]
    assert (last["ports::n_out"], last["ports::label_out"]) == ("6", "hello!"), "the set's values, typed"


def test_a_connection_between_types_is_refused_at_export_in_one_line(tmp_path, foreign_fmu):
    scenario = scenario_file(tmp_path, {
        "components": {"ports": {"fmu": str(foreign_fmu("ports"))}, "lowpass": {"fmu": str(foreign_fmu("lowpass"))}},
        "connections": ["ports.n_out -> lowpass.u"], "experiment": EXPERIMENT})
    assert cosim.run(scenario, progress=False).data["lowpass.y"][-1] > 1.0, "our master takes it"
    with pytest.raises(ScenarioError, match=r"scenario.yaml:\d+: connections\[0\]: ports.n_out -> lowpass.u: an "
                                            r"Integer output into a Real input cannot go into an SSP package .*ecos "
                                            r"refuses them\); connect an output and an input of one type") as raised:
        export_ssp(scenario, tmp_path / "mixed.ssp")
    assert "\n" not in str(raised.value) and not (tmp_path / "mixed.ssp").exists()


def test_string_start_values_travel_and_a_failed_export_leaves_what_was_there(tmp_path, monkeypatch):
    package = export_ssp(SCENARIOS / "hil_balance.yaml", tmp_path / "hil.ssp")
    read_ssd(str(package), validate=True)
    robot = {p.name: (p.type, p.value) for p in read_ssv(str(package), resource="resources/robot.ssv").parameters}
    assert robot["backend"] == ("String", "socket") and robot["server_host"] == ("String", "localhost")
    controller = read_ssv(str(package), resource="resources/controller.ssv").parameters
    assert "estimator" not in {p.name for p in controller}, "an Enumeration of ours travels in its FMU (ecos)"
    imported = import_ssp(package, tmp_path / "unpacked")["components"]
    assert imported["robot"]["parameters"]["backend"] == "socket"
    estimator = next(v for v in read_model_description(imported["controller"]["fmu"]).modelVariables
                     if v.name == "estimator")
    assert int(estimator.start) == next(int(i.value) for i in estimator.declaredType.items if i.name == "kalman")
    before = package.read_bytes()

    def fail(*arguments):
        raise RuntimeError("a bug half way")
    monkeypatch.setattr(cosim.ssp, "_parameter_set", fail)  # after the first FMU is in
    with pytest.raises(RuntimeError, match="half way"):
        export_ssp(SCENARIOS / "pendulum_swing.yaml", package)
    assert package.read_bytes() == before and sorted(os.listdir(tmp_path)) == ["hil.ssp", "unpacked"]


def _package(tmp_path, foreign_fmu, system: str) -> Path:
    """An .ssp of another tool's: ``system``, the System element's content, over lowpass,
    stopper and ports."""
    package = tmp_path / "hand.ssp"
    with zipfile.ZipFile(package, "w") as archive:
        archive.writestr("SystemStructure.ssd", f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="{NS['ssd']}" xmlns:ssc="{NS['ssc']}" xmlns:ssv="{NS['ssv']}"
    version="1.0" name="hand">
  <ssd:System name="hand">{system}</ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="0.1"/>
</ssd:SystemStructureDescription>""")
        for name in ("lowpass", "stopper", "ports"):
            archive.write(foreign_fmu(name), f"resources/{name}.fmu")
    read_ssd(str(package), validate=True)
    return package


def _values(name: str, parameters: str) -> str:
    return f"""<ssd:ParameterValues><ssv:ParameterSet version="1.0" name="{name}"><ssv:Parameters>{parameters}
        </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues>"""


ELEMENTS = f"""
    <ssd:Elements>
      <ssd:Component name="lowpass" source="resources/lowpass.fmu">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="y_gain" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding>{_values("lowpass", '''
          <ssv:Parameter name="k"><ssv:Real value="0.5"/></ssv:Parameter>
          <ssv:Parameter name="u"><ssv:Real value="3.0"/></ssv:Parameter>''')}
        </ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="stopper" source="resources/stopper.fmu">
        <ssd:Connectors><ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector></ssd:Connectors>
      </ssd:Component>
      <ssd:Component name="ports" source="resources/ports.fmu"/>
    </ssd:Elements>"""


def test_inline_parameter_values_are_applied(tmp_path, foreign_fmu):
    """A component's inline set (names relative to it) and the system's (with a prefix), of
    every type ssv has but Binary."""
    package = _package(tmp_path, foreign_fmu, f"""
    <ssd:ParameterBindings><ssd:ParameterBinding prefix="ports.">{_values("system", '''
      <ssv:Parameter name="n_in"><ssv:Integer value="4"/></ssv:Parameter>
      <ssv:Parameter name="on_in"><ssv:Boolean value="1"/></ssv:Parameter>
      <ssv:Parameter name="mode_in"><ssv:Enumeration value="fast"/></ssv:Parameter>
      <ssv:Parameter name="label_in"><ssv:String value="hi"/></ssv:Parameter>''')}
    </ssd:ParameterBinding></ssd:ParameterBindings>{ELEMENTS}""")
    assert import_ssp(package, tmp_path / "unpacked")["components"]["ports"]["start"] == {
        "n_in": 4, "on_in": True, "mode_in": "fast", "label_in": "hi"}
    data = cosim.run(package, tmp_path / "out", progress=False).data
    assert data["lowpass.y_gain"][-1] == 1.5, "k = 0.5 (the FMU's own: 2) times u = 3"
    assert (data["ports.n_out"][-1], data["ports.mode_out"][-1], data["ports.speed"][-1]) == (8, 3, 12.0)


def test_connections_through_the_system_s_connectors_become_direct(tmp_path, foreign_fmu):
    connectors = """
    <ssd:Connectors>
      <ssd:Connector name="through" kind="output"><ssc:Real/></ssd:Connector>
      <ssd:Connector name="free" kind="input"><ssc:Real/></ssd:Connector>
      <ssd:Connector name="out" kind="output"><ssc:Real/></ssd:Connector>
    </ssd:Connectors>"""
    connections = """
    <ssd:Connections>
      <ssd:Connection startElement="lowpass" startConnector="y_gain" endConnector="through"/>
      <ssd:Connection startElement="stopper" startConnector="u" endConnector="through">
        <ssc:LinearTransformation factor="2.0" offset="1.0"/>
      </ssd:Connection>
      <ssd:Connection startConnector="free" endElement="lowpass" endConnector="u"/>
      <ssd:Connection startElement="lowpass" startConnector="y" endConnector="out"/>
    </ssd:Connections>"""
    package = _package(tmp_path, foreign_fmu, connectors + ELEMENTS + connections)
    with pytest.warns(UserWarning, match=r"hand.ssp: system connector free is fed by nothing in the package; the "
                                         r"inputs it feeds keep their start values: lowpass.u$"):
        data = cosim.run(package, tmp_path / "out", progress=False).data
    assert data["stopper.x"][-1] == pytest.approx((2 * 1.5 + 1) * 0.1, abs=1e-12), "stopper.u = 2 y_gain + 1"
    twice = connections.replace('startConnector="y" endConnector="out"', 'startConnector="y" endConnector="through"')
    package = _package(tmp_path, foreign_fmu, connectors + ELEMENTS + twice)
    with pytest.raises(ScenarioError, match=r"hand.ssp: system connector through is fed by lowpass.y_gain and "
                                            r"lowpass.y; a connector takes one connection$"):
        cosim.run(package, tmp_path / "twice", progress=False)


def test_a_package_is_unpacked_away_from_it(tmp_path, foreign_fmu):
    folder = tmp_path / "packages"
    package = export_ssp(_ports(tmp_path, foreign_fmu, n_in=3), folder / "ports.ssp")
    cosim.run(package, tmp_path / "out", progress=False)
    assert os.listdir(folder) == ["ports.ssp"]
    mapping = import_ssp(package)
    unpacked = unpacked_folder(package)
    try:
        assert unpacked.parent == Path(tempfile.gettempdir())
        assert Path(mapping["components"]["ports"]["fmu"]) == unpacked.resolve() / "resources" / "ports.fmu"
        assert os.listdir(folder) == ["ports.ssp"]
    finally:
        shutil.rmtree(unpacked)


@pytest.mark.parametrize("file, damage, message", [
    ("SystemStructure.ssd", lambda text: text.replace('kind="output"', 'kind="sideways"', 1),
     r"SystemStructure.ssd: SystemStructure.ssd does not follow the SSP 1.0 schema: ERROR \(line \d+, column \d+\): "
     r"Element 'ssd:Connector', attribute 'kind'"),
    ("SystemStructure.ssd", lambda text: text[:-40],
     r"SystemStructure.ssd: SystemStructure.ssd is not well-formed XML"),
    ("resources/ports.ssv", lambda text: text.replace('value="3"', 'value="three"'),
     r"SystemStructure.ssd: resources/ports.ssv does not follow the SSP 1.0 schema: .*'three' is not a valid value"),
    ("resources/ports.ssv", None, r"SystemStructure.ssd: no parameter file resources/ports.ssv, which a "
                                  r"ParameterBinding names \(relative to SystemStructure.ssd\); add it or remove"),
], ids=["not the schema's", "not XML", "a parameter file not the schema's", "a parameter file missing"])
def test_a_bare_ssd_is_checked_against_the_schema(tmp_path, foreign_fmu, file, damage, message):
    package = export_ssp(_ports(tmp_path, foreign_fmu, n_in=3), tmp_path / "ports.ssp")
    bare = tmp_path / "bare"
    zipfile.ZipFile(package).extractall(bare)
    if damage:
        (bare / file).write_text(damage((bare / file).read_text()))
    else:
        (bare / file).unlink()
    with pytest.raises(ScenarioError, match=message) as raised:
        cosim.run(bare / "SystemStructure.ssd", tmp_path / "out", progress=False)
    assert "\n" not in str(raised.value)


def test_a_bare_ssd_runs_like_its_package(tmp_path, foreign_fmu):
    package = export_ssp(_ports(tmp_path, foreign_fmu), tmp_path / "ports.ssp")
    zipfile.ZipFile(package).extractall(tmp_path / "bare")
    bare = cosim.run(tmp_path / "bare" / "SystemStructure.ssd", tmp_path / "a", progress=False).data
    packed = cosim.run(package, tmp_path / "b", progress=False).data
    for column in packed.dtype.names:
        np.testing.assert_array_equal(bare[column], packed[column], err_msg=column)
