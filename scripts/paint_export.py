"""Snakemake wrapper: one measured paint as a USD material (and .usdz)."""

from otmorph.stages.logs import run_logged
from otmorph.stages.material_export import export_paint_material

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    export_paint_material,
    paint=snakemake.wildcards.paint,
    ingest=snakemake.input.ingest,
    paint_summary=snakemake.input.paint_summary,
    statistics_summary=snakemake.input.statistics_summary,
    textures={"cdf": snakemake.input.cdf, "box_corners": snakemake.input.box_corners},
    output_color_table=snakemake.output.color_table,
    output_usda=snakemake.output.usda,
    output_usdz=snakemake.output.usdz,
)
