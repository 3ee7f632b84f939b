"""The studies layer: many runs towards one answer.

Whirl probes (quiet and kicked starts), the paper's studies (S1–S7) and any
other study as a table of cases, their reports, and the worker that runs one
case on a pool. Imports the output layer and below.

The names of :mod:`drillstring.studies.study` are this package's own, so
``ds.studies.run_study`` and ``ds.studies.Study`` read as before.
"""

from .study import (
    INDEX,
    PRESETS,
    Study,
    apply_changes,
    load_study,
    preset,
    read_index,
    run_case,
    run_study,
)

__all__ = ["INDEX", "PRESETS", "Study", "apply_changes", "load_study", "preset", "read_index", "run_case",
           "run_study"]
