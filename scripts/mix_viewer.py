"""Snakemake wrapper: the browser viewer page of one mix, its weights on sliders."""

from otmorph.stages.logs import run_logged
from otmorph.stages.viewers import write_mix_viewer

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    write_mix_viewer,
    mix=snakemake.wildcards.mix,
    material=snakemake.input.material,
    mix_summary=snakemake.input.summary,
    mode=snakemake.params.mode,
    weights=[list(weights) for weights in snakemake.params.weights],
    output_page=snakemake.output.page,
)
