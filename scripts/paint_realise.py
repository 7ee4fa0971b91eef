"""Snakemake wrapper: one realised material of a mix at one weight vector."""

from otmorph.stages.logs import run_logged
from otmorph.stages.mixes import realise_mix

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    realise_mix,
    material=snakemake.input.material,
    mix_summary=snakemake.input.summary,
    weights=list(snakemake.params.weights),
    mode=snakemake.params.mode,
    output_cdf=snakemake.output.cdf,
    output_inverse_cdf=snakemake.output.inverse_cdf,
    output_box_corners=snakemake.output.box_corners,
    output_random=snakemake.output.random,
    output_color_table=snakemake.output.color_table,
    output_summary=snakemake.output.summary,
)
