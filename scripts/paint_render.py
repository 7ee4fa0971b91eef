"""Snakemake wrapper: a sphere of one paint, and the shader checked against the CPU reference."""

from otmorph.io.flake_textures import FLAKE_TEXTURE_NAMES
from otmorph.stages.logs import run_logged
from otmorph.stages.paint_render import render_paint

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    render_paint,
    paint=snakemake.wildcards.paint,
    statistics_summary=snakemake.input.statistics_summary,
    textures={name: getattr(snakemake.input, name) for name in FLAKE_TEXTURE_NAMES},
    paint_summary=snakemake.input.paint_summary,
    ingest=snakemake.input.ingest,
    output_picture=snakemake.output.picture,
    output_summary=snakemake.output.summary,
)
