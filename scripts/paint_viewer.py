"""Snakemake wrapper: the browser viewer page of one paint."""

from otmorph.io.flake_textures import FLAKE_TEXTURE_NAMES
from otmorph.stages.logs import run_logged
from otmorph.stages.viewers import write_paint_viewer

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    write_paint_viewer,
    paint=snakemake.wildcards.paint,
    statistics_summary=snakemake.input.statistics_summary,
    textures={name: getattr(snakemake.input, name) for name in FLAKE_TEXTURE_NAMES},
    paint_summary=snakemake.input.paint_summary,
    ingest=snakemake.input.ingest,
    output_page=snakemake.output.page,
)
