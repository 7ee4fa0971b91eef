"""Snakemake wrapper: one realised mix as a USD material (and .usdz)."""

from otmorph.stages.logs import run_logged
from otmorph.stages.material_export import export_mix_material

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    export_mix_material,
    mix=snakemake.wildcards.mix,
    realised_summary=snakemake.input.summary,
    textures={
        "cdf": snakemake.input.cdf,
        "box_corners": snakemake.input.box_corners,
        "color_table": snakemake.input.color_table,
    },
    output_usda=snakemake.output.usda,
    output_usdz=snakemake.output.usdz,
)
