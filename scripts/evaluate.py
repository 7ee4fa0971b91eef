"""Snakemake wrapper: leave-one-out evaluation of a sequence."""

from otmorph.stages.evaluate import evaluate_sequence
from otmorph.stages.logs import run_logged

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    evaluate_sequence,
    aligned=snakemake.input.aligned,
    align_summary=snakemake.input.align_summary,
    transports=list(snakemake.input.transports),
    times=list(snakemake.params.times),
    settings=dict(snakemake.params.settings),
    up_axis=snakemake.params.up_axis,
    threads=snakemake.threads,
    truths=list(snakemake.input.truths) or None,
    output_summary=snakemake.output.summary,
    output_picture=snakemake.output.picture,
)
