"""Workflow stages: read artifacts → run algorithms → write artifacts.

One function per stage; the Snakemake scripts and the ``otmorph`` CLI call
the same functions.
"""
