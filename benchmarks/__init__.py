"""The benchmark harness of smcvel-pin: per-call compute time of the controllers, the plant
and the closed loop, as ratios to bare Pinocchio calls measured in the same run.

It lives beside the package, not in it (``pip install smcvel-pin`` does not ship it), and
uses only the package's public API. Run it with ``python benchmarks/run.py`` (``make
bench``); see ``benchmarks/README.md`` for the method and a run.

Modules: :mod:`~benchmarks.scenarios` (the registry: robots and what is timed),
:mod:`~benchmarks.naive` (the textbook baseline), :mod:`~benchmarks.measure` (the
interleaved rounds), :mod:`~benchmarks.memory` (the peak-RSS probe),
:mod:`~benchmarks.report` (pyperf JSON, table, comparison), :mod:`~benchmarks.legacy`
(reports of the harness before the restructure), and the scripts ``run.py``,
``interleave_check.py`` and ``profile_trip.py``.
"""
