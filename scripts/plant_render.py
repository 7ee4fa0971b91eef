"""Snakemake wrapper: offscreen previews of one plant animation."""

from otmorph.stages.logs import run_logged
from otmorph.stages.plant_render import render_plant_previews

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    render_plant_previews,
    animation=snakemake.input.animation,
    width=snakemake.params.width,
    height=snakemake.params.height,
    output_frames=snakemake.output.frames,
    output_gif=snakemake.output.gif,
    output_sheet=snakemake.output.sheet,
)
