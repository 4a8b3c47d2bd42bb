"""What a design does, built on the physics: the extension, the verdict, the critical values,
the design solutions, the searches, sweeps and Monte Carlo, and the timing of motions.

* :mod:`mera.analysis.extension`: the symmetric extension path (paper Fig. 13) and its torques;
* :mod:`mera.analysis.verdict`: one verdict engine (extends / locks / over torque), used by every
  command and the app;
* :mod:`mera.analysis.critical`: the critical clearance, limit payload and contracted angle,
  located by continuation;
* :mod:`mera.analysis.solutions`: design changes that fix a lock, each judged by the verdict;
* :mod:`mera.analysis.search`, :mod:`~mera.analysis.sweeps`, :mod:`~mera.analysis.montecarlo`:
  many designs or many clearances;
* :mod:`mera.analysis.timing`: motions and their timing within the motors' limits;
* :mod:`mera.analysis.summary`: the summary ``mera analyze`` prints.

A new design solution goes into :mod:`mera.analysis.solutions` (docs/contributing.md).
"""
