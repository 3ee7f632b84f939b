"""The running layer: turning a case into results.

The solver (the core's Solver behind a Python face), ``simulate`` and
``resume``, and the result files they stream to (with checkpoints, and the
``ds.drillstring`` accessor that carries a result's case and grid). Imports
the input layer and below.
"""
