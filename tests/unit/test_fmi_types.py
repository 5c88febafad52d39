"""cosim.fmi_types.typed with fake model variables, and cosim.resolver.resolve with fake resolvers."""

from types import SimpleNamespace

import pytest

import cosim.resolver
from cosim.errors import UserError
from cosim.fmi_types import NUMERIC, TYPES, TYPES3, kind_of, typed
from cosim.resolver import Resolver, register, resolve


def variable(kind, name="c.v"):
    return SimpleNamespace(type=kind, name=name)


@pytest.mark.parametrize("kind, value, expected", [
    ("Real", "1.5", 1.5), ("Real", " -2e-3 ", -0.002), ("Real", "3", 3.0), ("Real", 3, 3.0), ("Real", 0.25, 0.25),
    ("Integer", "42", 42), ("Integer", " -7 ", -7), ("Integer", 5, 5), ("Integer", 2.0, 2),
    ("Enumeration", "2", 2), ("Enumeration", 3, 3),
    ("Boolean", "true", True), ("Boolean", "FALSE", False), ("Boolean", "1", True), ("Boolean", "0", False),
    ("Boolean", True, True),
    ("String", " text ", " text "),
])
def test_values_and_command_line_text_become_the_variables_type(kind, value, expected):
    result = typed(variable(kind), value, text=True)
    assert result == expected and type(result) is type(expected)


@pytest.mark.parametrize("kind, value", [("Real", "1.5"), ("Integer", "42"), ("Boolean", "true")])
def test_a_scenario_s_text_is_not_a_number(kind, value):
    """A quoted number in a scenario file is a mistake the file should show, not a value."""
    with pytest.raises(ValueError, match=f"is not an? {kind} value"):
        typed(variable(kind), value)


@pytest.mark.parametrize("kind, value, article", [
    ("Real", True, "a"), ("Real", "abc", "a"), ("Real", None, "a"), ("Real", [1.0], "a"),
    ("Integer", 2.5, "an"), ("Integer", "2.5", "an"), ("Integer", "1e3", "an"), ("Integer", False, "an"),
    ("Enumeration", 1.0, "an"),
    ("Boolean", 1, "a"), ("Boolean", "yes", "a"), ("Boolean", 0.0, "a"),
    ("String", 5, "a"),
])
def test_wrong_kinds_are_refused_naming_the_variable(kind, value, article):
    with pytest.raises(ValueError) as caught:
        typed(variable(kind, "body.phi_B"), value, text=True)
    assert str(caught.value).endswith(f"is not {article} {kind} value for body.phi_B")


def enumeration(minimum=None, maximum=None):
    items = [SimpleNamespace(name=n, value=str(v)) for v, n in enumerate(("torque", "measured", "back_emf"))]
    return SimpleNamespace(type="Enumeration", name="c.law", min=minimum, max=maximum,
                           declaredType=SimpleNamespace(name="VoltageLaw", items=items))


def test_an_enumeration_by_item_name_within_what_the_variable_admits():
    assert typed(enumeration(), "back_emf") == 2 and typed(enumeration(), 1) == 1
    assert typed(enumeration(), "2", text=True) == 2
    with pytest.raises(ValueError, match="'kalman' is not an item of VoltageLaw for c.law: use one of "
                                         "torque, measured, back_emf"):
        typed(enumeration(), "kalman")
    with pytest.raises(ValueError, match=r"0 is not an item of VoltageLaw for c.law: use one of 1 \(measured\), "
                                         r"2 \(back_emf\)"):
        typed(enumeration(minimum="1", maximum="2"), 0)
    with pytest.raises(ValueError, match="'torque' is not an item"):
        typed(enumeration(minimum="1"), "torque")


def test_the_type_table():
    assert TYPES["Enumeration"].accessor == "Integer", "enumerations travel as integers"
    assert {name: TYPES[name].kind for name in TYPES} == {name: name for name in TYPES}, "FMI 2.0's names are the kinds"
    assert {TYPES3[name].kind for name in ("Float32", "Float64")} == {"Real"} and TYPES3["Enumeration"].accessor == "Int64"
    assert "String" not in NUMERIC and TYPES["String"].numpy is None, "Strings are not recorded"


@pytest.fixture
def only_these_resolvers(monkeypatch):
    """A fresh registry, without the installed entry points (singletrack's would build FMUs)."""
    monkeypatch.setattr(cosim.resolver, "_registered", [])
    monkeypatch.setattr(cosim.resolver, "_discovered", [])


def test_an_existing_fmu_file_wins_over_a_resolver_s_name(tmp_path, only_these_resolvers):
    """A path says exactly which file; no resolver is asked (a broken one cannot get in the way)."""
    (tmp_path / "x.fmu").write_bytes(b"")
    offered = tmp_path / "elsewhere" / "offered.fmu"
    asked = []
    register(Resolver(("x.fmu", "y.fmu"), lambda name: asked.append(name) or offered))
    assert resolve("x.fmu", tmp_path) == (tmp_path / "x.fmu").resolve() and asked == []
    assert resolve("y.fmu", tmp_path) == offered and asked == ["y.fmu"], "no such file: the resolver's"


def test_the_first_registered_resolver_wins(tmp_path, only_these_resolvers):
    register(Resolver(("Motor",), lambda name: tmp_path / "first.fmu"))
    register(Resolver(("Motor", "Body"), lambda name: tmp_path / f"second_{name}.fmu"))
    assert resolve("Motor", tmp_path) == tmp_path / "first.fmu"
    assert resolve("Body", tmp_path) == tmp_path / "second_Body.fmu"


def test_registered_resolvers_come_before_the_installed_ones(tmp_path, monkeypatch):
    monkeypatch.setattr(cosim.resolver, "_registered", [])
    register(Resolver(("DCMotor",), lambda name: tmp_path / "mine.fmu"))  # shadows singletrack's: no build
    assert resolve("DCMotor", tmp_path) == tmp_path / "mine.fmu"


def test_a_relative_path_to_an_fmu_file_resolves(tmp_path, only_these_resolvers):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "x.fmu").write_bytes(b"")
    assert resolve("sub/x.fmu", tmp_path) == (tmp_path / "sub" / "x.fmu").resolve()
    assert resolve("sub/../sub/x.fmu", tmp_path) == (tmp_path / "sub" / "x.fmu").resolve()
    assert resolve(str(tmp_path / "sub" / "x.fmu"), tmp_path / "sub").is_absolute()


def test_an_unknown_name_lists_the_known_names(tmp_path, only_these_resolvers):
    register(Resolver(("Alpha", "Beta"), lambda name: tmp_path / name))
    register(Resolver(("Gamma",), lambda name: tmp_path / name))
    with pytest.raises(UserError) as caught:
        resolve("Delta", tmp_path)
    assert str(caught.value) == (f"unknown FMU 'Delta'; use one of Alpha, Beta, Gamma or the path of a .fmu file "
                                 f"(relative to {tmp_path})")


def test_without_resolvers_only_paths_are_offered(tmp_path, only_these_resolvers):
    (tmp_path / "model.zip").write_bytes(b"")
    for name in ("Delta", "model.zip", "missing.fmu"):
        with pytest.raises(UserError) as caught:
            resolve(name, tmp_path)
        assert str(caught.value) == f"unknown FMU '{name}'; use the path of a .fmu file (relative to {tmp_path})"


def test_singletrack_offers_its_fmus_through_the_entry_point(monkeypatch):
    from fmus import FMU_NAMES
    monkeypatch.setattr(cosim.resolver, "_registered", [])
    monkeypatch.setattr(cosim.resolver, "_discovered", None)  # discover again (loads, builds nothing)
    assert set(FMU_NAMES) <= set(cosim.resolver.known_names())
    assert {"DCMotor", "ReactionWheelBody", "Encoder", "PlanarKinematics"} <= set(FMU_NAMES)


def test_an_fmi3_array_is_no_scalar():
    """An FMI 3.0 variable with dimensions is not a number the master connects or records."""
    assert kind_of(SimpleNamespace(type="Float64", dimensions=[SimpleNamespace(start="2")])) == "Array"
    assert kind_of(SimpleNamespace(type="Float64", dimensions=[])) == "Real" and "Array" not in NUMERIC
