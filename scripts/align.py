"""Snakemake wrapper: align the scans of one sequence."""

from otmorph.stages.logs import run_logged
from otmorph.stages.plants import align_sequence

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    align_sequence,
    scan_arrays=list(snakemake.input.arrays),
    up_axis=snakemake.params.up_axis,
    method=snakemake.params.method,
    seed=snakemake.params.seed,
    on_failure=snakemake.params.on_failure,
    sequence_summary=snakemake.input.sequence,
    output_arrays=snakemake.output.arrays,
    output_summary=snakemake.output.summary,
    output_picture=snakemake.output.picture,
)
