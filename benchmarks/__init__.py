"""The benchmarks of smcvel-pin, beside the package (not shipped with it): a registry of
scenarios (:mod:`~benchmarks.scenarios`), the interleaved rounds and the command line
(``run.py``, ``make bench``), pyperf's JSON, the targets and the figure
(:mod:`~benchmarks.report`), the Monte Carlo end to end (:mod:`~benchmarks.montecarlo`)
and the paper trip under a profiler (``profile_trip.py``, ``make profile``).
"""
