"""Snakemake wrapper: a row of spheres along one mix."""

from otmorph.stages.logs import run_logged
from otmorph.stages.paint_render import render_mix

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    render_mix,
    mix=snakemake.wildcards.mix,
    material=snakemake.input.material,
    mix_summary=snakemake.input.summary,
    mode=snakemake.params.mode,
    output_picture=snakemake.output.picture,
)
