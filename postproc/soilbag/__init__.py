"""soilbag: run the package's decks and post-process their outputs.

Modules: ``readers`` (LIGGGHTS logs, dumps, tables), ``runner`` (launch decks under
mpirun), ``progress`` (percent done / time left), ``main`` (the ``make run`` job).
"""
