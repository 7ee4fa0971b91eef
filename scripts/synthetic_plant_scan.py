"""Snakemake wrapper: one synthetic plant scan."""

from otmorph.stages.logs import run_logged
from otmorph.stages.synthetic import generate_plant_scan

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    generate_plant_scan,
    times=list(snakemake.params.times),
    index=int(snakemake.wildcards.index),
    preset=snakemake.params.preset,
    seed=snakemake.params.seed,
    labels=snakemake.params.labels,
    decay=snakemake.params.decay,
    displace=snakemake.params.displace,
    output=snakemake.output.scan,
    truth=snakemake.output.truth,
)
