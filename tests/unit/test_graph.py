"""cosim.graph.resolution_plan on small hand-made graphs: order, batching, algebraic loops."""

import random

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from cosim.graph import Loop, Read, Write, resolution_plan


def steps(plan):
    """The plan as ('read'|'write', component, sorted items) tuples, loops as ('loop', ...)."""
    out = []
    for item in plan:
        if isinstance(item, Read):
            out.append(("read", item.component, sorted(item.variables)))
        elif isinstance(item, Write):
            out.append(("write", item.component, sorted(item.connections)))
        else:
            out.append(("loop", item.components, item.connections, item.outputs))
    return out


def positions(plan, connections):
    """Where each node is resolved: ('out', comp, var) and ('in', number) -> index in the plan."""
    where = {}
    for index, item in enumerate(plan):
        if isinstance(item, Read):
            for variable in item.variables:
                where[("out", item.component, variable)] = index
        elif isinstance(item, Write):
            for number in item.connections:
                where[("in", number)] = index
        else:
            for number in item.connections:
                where[("in", number)] = index
            for component, variable in item.outputs:
                where[("out", component, variable)] = index
    return where


def test_chain_through_a_feedthrough_is_in_dependency_order():
    # a.y -> b.u; b.u feeds b.z through; b.z -> c.v
    connections = [(("a", "y"), ("b", "u")), (("b", "z"), ("c", "v"))]
    plan = resolution_plan(connections, {("a", "y"), ("b", "z")}, {("b", "u"): {("b", "z")}})
    assert steps(plan) == [("read", "a", ["y"]), ("write", "b", [0]), ("read", "b", ["z"]),
                           ("write", "c", [1])]


def test_reads_and_writes_of_one_component_are_batched():
    # two outputs of a into two inputs of b, no feedthrough: one get and one set
    connections = [(("a", "y1"), ("b", "u1")), (("a", "y2"), ("b", "u2"))]
    plan = resolution_plan(connections, {("a", "y1"), ("a", "y2")}, {})
    assert steps(plan) == [("read", "a", ["y1", "y2"]), ("write", "b", [0, 1])]


def test_writes_from_two_sources_into_one_component_are_one_batch():
    connections = [(("a", "y"), ("c", "u1")), (("b", "y"), ("c", "u2"))]
    plan = resolution_plan(connections, {("a", "y"), ("b", "y")}, {})
    kinds = steps(plan)
    assert sorted(kinds[:2]) == [("read", "a", ["y"]), ("read", "b", ["y"])]
    assert kinds[2:] == [("write", "c", [0, 1])]


def test_batching_never_reads_an_output_before_what_it_depends_on():
    # a.y1 -> b.u -> (feedthrough) b.z -> a.w -> (feedthrough) a.y2: y1 and y2 cannot be one read
    connections = [(("a", "y1"), ("b", "u")), (("b", "z"), ("a", "w"))]
    feedthrough = {("b", "u"): {("b", "z")}, ("a", "w"): {("a", "y2")}}
    plan = resolution_plan(connections, {("a", "y1"), ("a", "y2"), ("b", "z")}, feedthrough)
    assert steps(plan) == [("read", "a", ["y1"]), ("write", "b", [0]), ("read", "b", ["z"]),
                           ("write", "a", [1]), ("read", "a", ["y2"])]


def test_feedthrough_to_an_output_nobody_needs_adds_nothing():
    connections = [(("a", "y"), ("b", "u"))]
    plan = resolution_plan(connections, {("a", "y")}, {("b", "u"): {("b", "unused")}})
    assert steps(plan) == [("read", "a", ["y"]), ("write", "b", [0])]


def test_two_component_algebraic_loop_is_one_loop_with_its_cycle():
    # a.y -> b.u, b.u feeds b.z, b.z -> a.w, a.w feeds a.y: a cycle through both
    connections = [(("a", "y"), ("b", "u")), (("b", "z"), ("a", "w"))]
    feedthrough = {("b", "u"): {("b", "z")}, ("a", "w"): {("a", "y")}}
    plan = resolution_plan(connections, {("a", "y"), ("b", "z")}, feedthrough)
    assert len(plan) == 1 and isinstance(plan[0], Loop)
    loop = plan[0]
    assert loop.components == ["a", "b"]
    assert loop.connections == [0, 1]
    assert loop.outputs == [("a", "y"), ("b", "z")]
    cycle = loop.cycle
    assert cycle[0] == cycle[-1] and len(cycle) == 5
    assert set(cycle) == {"a.y", "b.u", "b.z", "a.w"}
    follows = {"a.y": "b.u", "b.u": "b.z", "b.z": "a.w", "a.w": "a.y"}  # the edges, by hand
    assert all(follows[x] == y for x, y in zip(cycle, cycle[1:]))


def test_the_same_wiring_without_one_feedthrough_has_no_loop():
    connections = [(("a", "y"), ("b", "u")), (("b", "z"), ("a", "w"))]
    plan = resolution_plan(connections, {("a", "y"), ("b", "z")}, {("b", "u"): {("b", "z")}})
    assert not any(isinstance(item, Loop) for item in plan)
    assert steps(plan) == [("read", "a", ["y"]), ("write", "b", [0]), ("read", "b", ["z"]),
                           ("write", "a", [1])]


def test_an_output_fed_back_to_its_own_feedthrough_input_is_a_loop():
    plan = resolution_plan([(("a", "y"), ("a", "u"))], {("a", "y")}, {("a", "u"): {("a", "y")}})
    assert len(plan) == 1 and isinstance(plan[0], Loop)
    assert plan[0].components == ["a"] and plan[0].connections == [0]
    assert plan[0].cycle[0] == plan[0].cycle[-1] and set(plan[0].cycle) == {"a.y", "a.u"}


def test_a_loop_sits_between_what_feeds_it_and_what_it_feeds():
    # s.y -> a.w (a.w feeds a.y), the a/b loop as above, then b.z -> c.v
    connections = [(("a", "y"), ("b", "u")), (("b", "z"), ("a", "w")), (("s", "y"), ("a", "x")),
                   (("b", "z"), ("c", "v"))]
    feedthrough = {("b", "u"): {("b", "z")}, ("a", "w"): {("a", "y")}, ("a", "x"): {("a", "y")}}
    plan = resolution_plan(connections, {("a", "y"), ("b", "z"), ("s", "y")}, feedthrough)
    kinds = steps(plan)
    assert kinds[0] == ("read", "s", ["y"])
    assert kinds[1] == ("write", "a", [2])
    assert kinds[2] == ("loop", ["a", "b"], [0, 1], [("a", "y"), ("b", "z")])
    assert kinds[3] == ("write", "c", [3])


def random_graph(rng, components=4, outputs=2, inputs=2, connections=6, feedthroughs=6):
    outs = [(f"c{i}", f"y{j}") for i in range(components) for j in range(outputs)]
    ins = [(f"c{i}", f"u{j}") for i in range(components) for j in range(inputs)]
    targets = rng.sample(ins, connections)
    conns = [(rng.choice(outs), target) for target in targets]
    feed = {}
    for _ in range(feedthroughs):
        component = f"c{rng.randrange(components)}"
        feed.setdefault((component, f"u{rng.randrange(inputs)}"), set()).add(
            (component, f"y{rng.randrange(outputs)}"))
    return conns, set(outs), feed


def test_random_graphs_order_every_edge_and_find_the_loops_scipy_finds():
    """Against scipy's strongly connected components: every edge between different groups
    goes forward in the plan, and exactly the nodes on a cycle end in a Loop."""
    rng = random.Random(7)
    loops_seen = 0
    for _ in range(300):
        connections, needed, feed = random_graph(rng)
        plan = resolution_plan(connections, needed, feed)
        nodes = [("out",) + o for o in sorted(needed)] + [("in", n) for n in range(len(connections))]
        number = {node: i for i, node in enumerate(nodes)}
        edges = []
        for n, (source, target) in enumerate(connections):
            edges.append((("out",) + source, ("in", n)))
            edges.extend((("in", n), ("out",) + o) for o in feed.get(target, ()) if o in needed)
        matrix = csr_matrix((np.ones(len(edges)), ([number[a] for a, _ in edges], [number[b] for _, b in edges])),
                            shape=(len(nodes), len(nodes)))
        _, labels = connected_components(matrix, directed=True, connection="strong")
        sizes = np.bincount(labels)
        on_cycle = {node for node in nodes if sizes[labels[number[node]]] > 1}
        where = positions(plan, connections)
        assert set(where) == set(nodes), "every node is resolved exactly once"
        in_loops = {node for node in nodes if isinstance(plan[where[node]], Loop)}
        assert in_loops == on_cycle
        loops_seen += sum(isinstance(item, Loop) for item in plan)
        for a, b in edges:
            if labels[number[a]] != labels[number[b]]:
                assert where[a] < where[b], (a, b, plan)
    assert loops_seen > 20, "the random graphs exercise loops too"


def test_recorded_outputs_and_inputs_that_feed_nothing_go_last_in_one_call_each():
    """a.y -> b.u (feeds b.z) and b.z -> c.v; a.x -> c.w; a.r and b.r only recorded: b.r joins
    b's read of z, a.r reads in a's batch (nothing written to a), c gets one write."""
    connections = [(("a", "y"), ("b", "u")), (("b", "z"), ("c", "v")), (("a", "x"), ("c", "w"))]
    needed = {("a", "y"), ("a", "x"), ("b", "z"), ("a", "r"), ("b", "r")}
    plan = resolution_plan(connections, needed, {("b", "u"): {("b", "z")}})
    assert steps(plan) == [("read", "a", ["r", "x", "y"]), ("write", "b", [0]), ("read", "b", ["r", "z"]),
                           ("write", "c", [1, 2])]
    assert plan[-1].final and not plan[1].final
