"""Snakemake wrapper: combine the ingested scans of one sequence."""

from otmorph.stages.ingest import ingest_sequence
from otmorph.stages.logs import run_logged

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    ingest_sequence,
    scan_summaries=list(snakemake.input.summaries),
    times=list(snakemake.params.times),
    up_axis=snakemake.params.up_axis,
    labels=snakemake.params.labels,
    max_size_ratio=snakemake.params.max_size_ratio,
    output=snakemake.output[0],
)
