"""The test bench from Python: the runtime and the trial session of ``cpgwalk run`` and
``cpgwalk evolve --device``, compiled in (no CLI needed).

- :func:`run`: one gait on the mock bench (simulated time) or a serial device (a real bench,
  or a pty of ``cpgwalk emulate``), its costs from the bench's sensors, the walk as numpy
  arrays, and the MCAP log.
- :class:`BenchTrials`: trials as an ask/tell session any optimiser drives one gait at a
  time (``session.evaluate(genes)`` is the cost to minimise), with the CLI's health checks,
  automatic resets, logs and files; ``resume=True`` replays the recorded trials to an
  optimiser rerun with the same seed, so no trial runs twice.

Ctrl-C during a trial makes the leg safe (the controller's ramp to the safe pose, the log
closed) and then raises ``KeyboardInterrupt``; an interrupted trial does not count.

Example, pycma on the mock bench::

    import cma
    from cpgwalk.bench import BenchTrials

    session = BenchTrials("runs/bench-cma", device="mock", trial_duration=2.0)
    lo, hi = zip(*session.bounds)
    unit = lambda u: [l + min(max(x, 0.0), 1.0) * (h - l) for x, l, h in zip(u, lo, hi)]
    es = cma.CMAEvolutionStrategy([0.5] * 12, 0.3, {"seed": 3, "popsize": 4})
    while len(session.trials) < 12:
        xs = es.ask()
        es.tell(xs, [session.evaluate(unit(x)) for x in xs])
    print(session.best())
"""

from __future__ import annotations

from ._cpgwalk import BenchTrials
from ._cpgwalk import bench_run as run

__all__ = ["BenchTrials", "run"]
