"""Comparisons of model against measurement or publication, one module per topic.

Each module is pure (parameter files, tables and summaries in as dicts and DataFrames; tables
out); :mod:`fwav_ident.pipeline.validate` reads the stage outputs, calls it and writes
``results/validation/<topic>...`` (docs/data-contract.md section 5). Topics:

- :mod:`~fwav_ident.validation.metrics`: measured-vs-predicted metrics the topics share;
- :mod:`~fwav_ident.validation.battery`: the battery forms against each discharge log;
- :mod:`~fwav_ident.validation.driveline`: [ISMA2018]'s claims beside our numbers;
- :mod:`~fwav_ident.validation.flight`: what each steady flight segment measured, and the
  phase-resolved plunge of the model against it (``compare_cycle``);
- :mod:`~fwav_ident.validation.published`: [Roberts2019]'s numbers beside ours.
"""
