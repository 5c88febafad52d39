"""The generated functions of the step loop (cosim.program)."""

from cosim.program import Source


def test_a_source_binds_each_object_once_and_keeps_its_text():
    table = [0.0, 0.0]
    source = Source("point", "t")
    first, again = source.bind(table, "values"), source.bind(table, "values")
    scale = source.bind(2.5, "gain")
    local = source.local()
    source.add(f"{local} = t * {scale}")
    source.add(f"{first}[1] = {local}")
    function = source.compile()
    assert first == again and first != scale, "one name per object"
    function(2.0)
    assert table == [0.0, 5.0]
    assert function.source.splitlines() == ["def point(t):", f"    {local} = t * {scale}", f"    {first}[1] = {local}"]


def test_an_empty_source_is_a_function_that_does_nothing():
    assert Source("nothing", "k, t").compile()(1, 0.5) is None
