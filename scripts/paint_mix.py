"""Snakemake wrapper: the interpolatable material of two or more paints."""

from otmorph.stages.logs import run_logged
from otmorph.stages.mixes import mix_paints

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    mix_paints,
    names=list(snakemake.params.names),
    clusters=list(snakemake.input.clusters),
    ingests=list(snakemake.input.ingests),
    paint_summaries=list(snakemake.input.paint_summaries),
    statistics_summaries=list(snakemake.input.statistics_summaries),
    random=snakemake.input.random,
    settings={"solver": snakemake.params.solver},
    output_material=snakemake.output.material,
    output_summary=snakemake.output.summary,
    output_cdf=snakemake.output.cdf,
    output_inverse_cdf=snakemake.output.inverse_cdf,
    output_corners=snakemake.output.corners,
    output_random=snakemake.output.random,
    output_color_tables=snakemake.output.color_tables,
)
