"""Snakemake wrapper: ingest one paint directory."""

from otmorph.stages.ingest import ingest_paint
from otmorph.stages.logs import run_logged

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    ingest_paint,
    path=snakemake.input.paint,
    output_arrays=snakemake.output.arrays,
    output_summary=snakemake.output.summary,
)
