"""Snakemake wrapper: reconstructed slices along a mix ramp of the first two paints."""

from otmorph.stages.logs import run_logged
from otmorph.stages.mixes import mix_ramp

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    mix_ramp,
    material=snakemake.input.material,
    mode=snakemake.params.mode,
    output_picture=snakemake.output.picture,
)
