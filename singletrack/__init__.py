"""singletrack, the application: the robot's FMUs (:mod:`fmus`, :mod:`hil`) on the generic
master (:mod:`cosim`), with the ``singletrack`` command (:mod:`singletrack.cli`), control
design, identification, sweeps and single-FMU simulation."""
