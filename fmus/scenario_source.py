"""A scenario's signals and events as an FMU, for a scenario that travels as an SSP package
(:mod:`cosim.ssp` writes the program, :func:`fmus.build.build_scenario_source` builds it):
each output drives one input of another component, as the scenario's signal or events did
(their shapes: :mod:`cosim.waveforms`, bundled in).

The program, ``resources/scenario_source.json``: ``{"outputs": [{"name", "kind"`` (Real,
Integer or Boolean) ``, "unit", "base_unit"`` (its SI exponents) ``, "description",
"shape"}]}``. An output's value at a communication point is its shape at that time.
"""

import json
from pathlib import Path

from pythonfmu import Boolean, Fmi2Variability, Integer, Real
from pythonfmu.default_experiment import DefaultExperiment

try:  # inside the built FMU the plumbing and the waveforms are bundled beside this module (fmus/build.py)
    from .plumbing import SingletrackSlave
    from .waveforms import waveform
except ImportError:  # imported from the source tree
    from cosim.waveforms import waveform
    from fmus.plumbing import SingletrackSlave

PROGRAM = "scenario_source.json"
KINDS = {"Real": (Real, float), "Integer": (Integer, int), "Boolean": (Boolean, bool)}


class ScenarioSource(SingletrackSlave):
    """The inputs a scenario drives, as functions of time."""

    description = "A scenario's signals and events, as outputs into the inputs they drive"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=0.001)
    internal_state = ("_time",)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        program = json.loads((Path(self.resources) / PROGRAM).read_text())
        self._time = 0.0
        for output in program["outputs"]:
            kind, convert = KINDS[output["kind"]]
            shape = waveform(output["shape"])
            if output.get("unit"):
                self.unit_definitions = {**self.unit_definitions, output["unit"]: output["base_unit"]}
            continuous = kind is Real and output["shape"]["signal"] != "events"
            self.output(output["name"], output.get("unit"), output["description"], kind=kind,
                        variability=Fmi2Variability.continuous if continuous else Fmi2Variability.discrete,
                        getter=lambda shape=shape, convert=convert: convert(shape(self._time)))

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._time = start_time

    def advance(self, time, step):
        self._time = time + step
