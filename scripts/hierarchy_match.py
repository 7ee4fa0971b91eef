"""Snakemake wrapper: match the segments of two scans."""

from otmorph.stages.logs import run_logged
from otmorph.stages.plants import match_pair

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    match_pair,
    segment_p=snakemake.input.source,
    segment_q=snakemake.input.target,
    pair=(int(snakemake.wildcards.source), int(snakemake.wildcards.target)),
    labels=snakemake.params.labels,
    up_axis=snakemake.params.up_axis,
    skeleton=snakemake.params.skeleton,
    skeleton_choice=snakemake.input.skeleton,
    settings=dict(snakemake.params.settings),
    output_arrays=snakemake.output.arrays,
    output_summary=snakemake.output.summary,
)
