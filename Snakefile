# otmorph: interpolation of measured graphics data by optimal transport.
# This file only sets the workflow up; rules live in workflow/rules/.
from snakemake.utils import min_version, validate

import otmorph.config as otmorph_config

min_version("9.0")


configfile: "config.yaml"


report: "workflow/report/workflow.rst"


# otmorph's schema validation and the checks beyond the schema first, on a copy with the
# defaults filled in, for messages that name the key ('plants.x.segment.k: -3 is less than
# the minimum of 1'), every problem at once; then Snakemake's, which fills the defaults into
# config itself.
CONFIG_ERRORS = otmorph_config.config_errors(config)[1]
if CONFIG_ERRORS:
    raise WorkflowError(
        "invalid configuration:\n" + "\n".join(f"  {error}" for error in CONFIG_ERRORS)
    )
validate(config, str(otmorph_config.SCHEMA_PATH))


include: "workflow/rules/common.smk"
include: "workflow/rules/synthetic.smk"
include: "workflow/rules/plants.smk"
include: "workflow/rules/paints.smk"


rule all:
    default_target: True
    input:
        final_outputs(),
