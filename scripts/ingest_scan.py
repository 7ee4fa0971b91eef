"""Snakemake wrapper: ingest one scan."""

from otmorph.stages.ingest import ingest_scan
from otmorph.stages.logs import run_logged

snakemake = globals()["snakemake"]
run_logged(
    snakemake.log[0],
    ingest_scan,
    path=snakemake.input.scan,
    labels=snakemake.params.labels,
    mesh_samples=snakemake.params.mesh_samples,
    columns=snakemake.params.columns,
    seed=snakemake.params.seed,
    output_arrays=snakemake.output.arrays,
    output_summary=snakemake.output.summary,
)
