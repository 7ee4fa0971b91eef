"""Snakemake wrapper: one synthetic paint directory."""

from otmorph.stages.logs import run_logged
from otmorph.stages.synthetic import generate_paint

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    generate_paint,
    model=snakemake.params.model,
    preset=snakemake.params.preset,
    seed=snakemake.params.seed,
    output=snakemake.output.paint,
)
