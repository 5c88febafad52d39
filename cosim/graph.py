"""The order in which a communication point is resolved, from the FMUs' ModelStructure.

Nodes are the outputs the run needs and the connected inputs. An edge runs from a
connection's output to its input, and from an input to every output of the same FMU
that depends on it directly (direct feedthrough). Strongly connected groups of nodes
are algebraic loops; the rest is put in topological order and cut into batches (all
reads, or all writes, of one component), so that one FMI call serves several variables.
"""

from dataclasses import dataclass, field


@dataclass
class Read:
    """Get outputs of one component."""

    component: str
    variables: list


@dataclass
class Write:
    """Set connected inputs of one component from their sources."""

    component: str
    connections: list  # indices into the system's connections
    final: bool = False  # no output needed at this point depends on these inputs


@dataclass
class Loop:
    """An algebraic loop: its connections and outputs, solved together by iteration."""

    components: list
    connections: list
    outputs: list  # (component, variable)
    cycle: list = field(default_factory=list)  # node names along one cycle, for messages


def strongly_connected(nodes, successors):
    """Tarjan's algorithm, iterative; returns the components in reverse topological order."""
    index, lowlink, on_stack, stack, result = {}, {}, set(), [], []
    counter = 0
    for root in nodes:
        if root in index:
            continue
        work = [(root, iter(successors.get(root, ())))]
        index[root] = lowlink[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            advanced = False
            for child in children:
                if child not in index:
                    index[child] = lowlink[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(successors.get(child, ()))))
                    advanced = True
                    break
                if child in on_stack:
                    lowlink[node] = min(lowlink[node], index[child])
            if advanced:
                continue
            work.pop()
            if work:
                parent = work[-1][0]
                lowlink[parent] = min(lowlink[parent], lowlink[node])
            if lowlink[node] == index[node]:
                group = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    group.append(member)
                    if member == node:
                        break
                result.append(group)
    return result


def resolution_plan(connections, needed_outputs, feedthrough):
    """Batches of reads, writes and loops that resolve one communication point.

    ``connections``: list of (source (comp, var), target (comp, var));
    ``needed_outputs``: set of (comp, var) to read; ``feedthrough``: (comp, input) -> set of
    (comp, output) depending on it directly.
    """
    successors: dict = {}
    nodes = [("out",) + o for o in sorted(needed_outputs)]
    for number, (source, target) in enumerate(connections):
        successors.setdefault(("out",) + source, []).append(("in", number))
        nodes.append(("in", number))
        for output in sorted(feedthrough.get(target, ())):
            if output in needed_outputs:
                successors.setdefault(("in", number), []).append(("out",) + output)
    leaves = [n for n in nodes if not successors.get(n)]  # nothing at this point depends on them
    groups = [g for g in strongly_connected(nodes, successors) if not (len(g) == 1 and g[0] in leaves)]
    plan = []
    for group in _batched_order(groups, successors, connections):
        looped = len(group) > 1 or group[0] in successors.get(group[0], ())
        if looped:
            plan.append(_loop(group, connections, successors))
        elif group[0][0] == "out":
            _append(plan, Read, group[0][1], group[0][2])
        else:
            number = group[0][1]
            _append(plan, Write, connections[number][1][0], number)
    _gather_leaves(plan, leaves, connections)
    return plan


def _gather_leaves(plan, leaves, connections):
    """Resolve the leaves last, one FMI call per component where possible: the outputs only
    recorded, with the component's last read if nothing is written to it after that read,
    else in a read of their own; then the writes to inputs no needed output depends on, a
    batch per component. Neither can change what the rest of the point reads."""
    writes, reads = {}, {}
    for node in leaves:
        if node[0] == "in":
            writes.setdefault(connections[node[1]][1][0], []).append(node[1])
        else:
            reads.setdefault(node[1], []).append(node[2])
    for component, variables in reads.items():
        last = next((op for op in reversed(plan) if _touches(op, component)), None)
        if isinstance(last, Read):
            last.variables.extend(variables)
        else:
            plan.append(Read(component, variables))
    for component, numbers in writes.items():
        plan.append(Write(component, numbers, final=True))


def _touches(op, component) -> bool:
    return component in op.components if isinstance(op, Loop) else op.component == component


def _batched_order(groups, successors, connections):
    """A topological order of the groups that keeps reads (or writes) of one component
    together where the dependencies allow, so they become one FMI call."""
    group_of = {node: index for index, group in enumerate(groups) for node in group}
    after = [set() for _ in groups]
    for index, group in enumerate(groups):
        for node in group:
            after[index] |= {group_of[s] for s in successors.get(node, ()) if group_of.get(s, index) != index}
    waiting = [0] * len(groups)
    for targets in after:
        for target in targets:
            waiting[target] += 1

    def batch_key(index):
        group = groups[index]
        if len(group) > 1:
            return ("loop", index)
        node = group[0]
        return ("out", node[1]) if node[0] == "out" else ("in", connections[node[1]][1][0])

    ready = [i for i in reversed(range(len(groups))) if waiting[i] == 0]  # Tarjan's order reversed
    order, last = [], None
    while ready:
        same = [i for i in ready if batch_key(i) == last]
        chosen = same[0] if same else ready[0]
        ready.remove(chosen)
        order.append(groups[chosen])
        last = batch_key(chosen)
        for target in sorted(after[chosen]):
            waiting[target] -= 1
            if waiting[target] == 0:
                ready.append(target)
    return order


def _append(plan, kind, component, item):
    """Add to the last batch if it is of the same kind and component, else start one."""
    last = plan[-1] if plan else None
    if isinstance(last, kind) and last.component == component:
        (last.variables if kind is Read else last.connections).append(item)
    else:
        plan.append(kind(component, [item]))


def _loop(group, connections, successors):
    members = set(group)
    numbers = sorted(n[1] for n in group if n[0] == "in")
    outputs = sorted((n[1], n[2]) for n in group if n[0] == "out")
    components = sorted({connections[n][1][0] for n in numbers} | {o[0] for o in outputs})
    return Loop(components, numbers, outputs, _one_cycle(group[0], members, successors, connections))


def _one_cycle(start, members, successors, connections):
    """Names along one cycle through ``start`` inside the loop, e.g. ['a.y', 'b.u', 'b.z', 'a.y']."""
    path, node, seen = [start], start, {start}
    while True:
        node = next(n for n in successors.get(node, ()) if n in members)
        if node in seen:
            path.append(node)
            break
        path.append(node)
        seen.add(node)
    cut = path.index(path[-1])

    def name(n):
        if n[0] == "out":
            return f"{n[1]}.{n[2]}"
        component, variable = connections[n[1]][1]
        return f"{component}.{variable}"
    return [name(n) for n in path[cut:]]
