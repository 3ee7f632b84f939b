"""The analysis layer: what results mean.

Metrics (GRMS, spectra, whirl classification), modes and Campbell diagrams,
field data. Reads results and cases; imports the running layer and below.
"""
