"""The output layer: what a user sees.

Plots, the report of a run and the short summaries the command line prints.
Imports the analysis layer and below.
"""
