"""soilbag: run the package's decks and post-process their outputs.

Command line: ``python3 -m soilbag COMMAND`` (``python3 -m soilbag --help``).

Layers, each importing only the ones before it:

* ``model``: the paper's bag and formulas: ``geometry`` (the stadium),
  ``formulas`` (Eqs. 4, 7, 13-16, strength), ``stiffness`` (exact critical time
  step), ``calibration`` (the package's calibrated constants in ``data/``);
* ``io``: files in and out: ``readers`` (logs, dumps, tables), ``generator``
  (bags and samples as data files), ``bagdata`` (data files for tests and
  benchmarks), ``decks`` (what a deck declares), ``runner`` (decks under mpirun);
* ``analysis``: numbers from runs: ``cyclic`` (a cyclic run against the
  formulas), ``metrics`` (per-cycle metrics), ``prep`` (a prepared sample),
  ``accuracy`` (errors, noise floor, Pareto front);
* ``presentation``: ``figures``, ``report``, ``progress``;
* ``studies``: what runs decks and writes results: ``paper`` (the main job),
  ``accuracy`` (the accuracy sweep) and ``accuracy_report`` (its page),
  ``biaxial``, ``stability``.
"""
