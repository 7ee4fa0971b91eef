# otmorph: interpolation of measured graphics data by optimal transport.
# This file only sets the workflow up; rules live in workflow/rules/.
from snakemake.utils import min_version, validate

min_version("9.0")


configfile: "config.yaml"


report: "workflow/report/workflow.rst"


validate(config, "workflow/schemas/config.schema.yaml")


include: "workflow/rules/common.smk"
include: "workflow/rules/synthetic.smk"
include: "workflow/rules/plants.smk"
include: "workflow/rules/paints.smk"


rule all:
    default_target: True
    input:
        final_outputs(),
