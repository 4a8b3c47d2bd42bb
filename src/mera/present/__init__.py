"""Showing results: tables and JSON with atomic file output (:mod:`mera.present.output`),
figures (:mod:`mera.present.plotting`, :mod:`mera.present.motor_plot`), the HTML report
(:mod:`mera.present.report`) and the MuJoCo export (:mod:`mera.present.mjcf`).

A new figure is a function of :mod:`mera.present.plotting` that takes results (arrays, never a
design to recompute) and returns a matplotlib figure."""
