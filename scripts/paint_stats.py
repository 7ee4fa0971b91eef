"""Snakemake wrapper: the statistical flake representation of one paint."""

from otmorph.stages.logs import run_logged
from otmorph.stages.paints import compute_paint_statistics

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    compute_paint_statistics,
    flakes=snakemake.input.flakes,
    paint_summary=snakemake.input.summary,
    settings=dict(snakemake.params.settings),
    seed=snakemake.params.seed,
    threads=snakemake.threads,
    output_cdf=snakemake.output.cdf,
    output_inverse_cdf=snakemake.output.inverse_cdf,
    output_box_corners=snakemake.output.box_corners,
    output_random=snakemake.output.random,
    output_summary=snakemake.output.summary,
    output_picture=snakemake.output.picture,
    output_clusters=snakemake.output.clusters,
)
