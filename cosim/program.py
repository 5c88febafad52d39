"""Functions compiled from generated Python source: the step loop as straight-line code.

The algorithm writes each phase of a macro step as a flat function: the FMI calls with
their value-reference arrays and buffers bound as globals, values moved slot to slot, no
lookups by name and no calls between ours and the FMUs'. A :class:`Source` collects the
lines and the objects they name; :meth:`Source.compile` makes the function, its text in
its ``source`` attribute (what a traceback's line numbers point into). The same text (each
run of a prepared system writes the same) is compiled once.
"""

import functools
import itertools
from contextlib import contextmanager


class Source:
    """The lines of one function and the objects they name."""

    def __init__(self, name: str, parameters: str):
        self.name, self.parameters = name, parameters
        self.lines: list = []
        self.depth = 1  # indentation of the next line, in levels
        self.namespace: dict = {}
        self._bound: dict = {}  # id of a bound object -> its name
        self.held: dict = {}  # what a local variable holds (the writer's key) -> the local's name
        self._counter = itertools.count()

    def bind(self, value, prefix: str) -> str:
        """The global name of ``value`` in the function (the same object, the same name)."""
        name = self._bound.get(id(value))
        if name is None:
            name = self._bound[id(value)] = f"{prefix}{next(self._counter)}"
            self.namespace[name] = value
        return name

    def local(self, prefix: str = "x") -> str:
        """A new local variable's name."""
        return f"{prefix}{next(self._counter)}"

    def add(self, line: str):
        self.lines.append("    " * self.depth + line)

    @contextmanager
    def block(self, header: str):
        """Lines under ``header`` (``for ...:``, ``if ...:``), one level in."""
        self.add(header)
        self.depth += 1
        try:
            yield
        finally:
            self.depth -= 1

    def compile(self):
        """The function, its source text in its ``source`` attribute."""
        text = f"def {self.name}({self.parameters}):\n" + "".join(f"{line}\n" for line in self.lines or ["    pass"])
        exec(_compiled(text, f"<cosim program: {self.name}>"), self.namespace)
        function = self.namespace[self.name]
        function.source = text
        return function


@functools.lru_cache(maxsize=1024)
def _compiled(text: str, filename: str):
    return compile(text, filename, "exec")
