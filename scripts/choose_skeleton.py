"""Snakemake wrapper: resolve segment.skeleton (auto) for a whole sequence."""

from otmorph.stages.logs import run_logged
from otmorph.stages.plants import choose_sequence_skeleton

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    choose_sequence_skeleton,
    aligned=snakemake.input.aligned,
    labels=snakemake.params.labels,
    up_axis=snakemake.params.up_axis,
    settings=dict(snakemake.params.settings),
    output_summary=snakemake.output.summary,
)
