"""Snakemake wrapper: segment one scan and build its hierarchy."""

from otmorph.stages.logs import run_logged
from otmorph.stages.plants import segment_scan

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    segment_scan,
    aligned=snakemake.input.aligned,
    index=int(snakemake.wildcards.index),
    labels=snakemake.params.labels,
    up_axis=snakemake.params.up_axis,
    settings=dict(snakemake.params.settings),
    skeleton_choice=snakemake.input.skeleton,
    output_arrays=snakemake.output.arrays,
    output_summary=snakemake.output.summary,
    output_picture=snakemake.output.picture,
)
