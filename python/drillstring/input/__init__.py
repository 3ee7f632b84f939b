"""The input layer: what a simulation is made of.

The case and its parameter groups (built from the core's schema), case
files, BHA tally sheets, well paths and the presets. Imports only
``drillstring.formulas`` and the core below it.
"""
