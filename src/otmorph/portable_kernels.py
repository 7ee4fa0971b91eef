"""The same floating-point kernels on every x86-64 machine with AVX2, for the same artifacts.

numpy picks its transcendental, reduction and sort kernels by the CPU's
instruction sets at run time, and OpenBLAS (numpy's and scipy's) and MKL
(inside open3d) pick their matrix kernels the same way. So the same code,
versions and seeds write other last bits on an AVX-512 machine than on an
AVX2-only one, and every artifact downstream of an ``exp`` differs: a rerun on
another node of a mixed SLURM cluster changes checksums, and no golden file
holds on both.

Capping the dispatch at x86-64-v3 (AVX2, FMA, BMI; every x86 CPU sold since
about 2015 has it) makes an AVX-512 machine run exactly the kernels an AVX2
one runs. The cost is small: otmorph's heavy loops are sparse products and
k-d tree queries, not the kernels AVX-512 widens. The variables must be in the
environment before numpy is first imported; :func:`pin_portable_kernels`
runs on ``import otmorph``, which the workflow's scripts, the ``otmorph``
command and the tests do first, and the workflow's jobs inherit them. A
variable already set (by you) is left alone; ``OTMORPH_NATIVE_KERNELS=1``
turns the pinning off for a run that wants the machine's own kernels.
"""

from __future__ import annotations

import os
from collections.abc import MutableMapping

NATIVE_KERNELS_VARIABLE = "OTMORPH_NATIVE_KERNELS"

# numpy 2.x names its dispatch targets by x86-64 level; X86_V3 is AVX2 + FMA + BMI.
# OpenBLAS's Haswell kernels are its AVX2 ones (Zen uses them too); MKL's
# conditional numerical reproducibility fixes its code path.
PORTABLE_KERNEL_ENVIRONMENT = {
    "NPY_ENABLE_CPU_FEATURES": "X86_V3",
    "OPENBLAS_CORETYPE": "Haswell",
    "MKL_CBWR": "AVX2",
}

# /proc/cpuinfo flags of x86-64-v3 (lzcnt is listed as abm).
X86_64_V3_FLAGS = frozenset({"avx", "avx2", "fma", "bmi1", "bmi2", "abm", "movbe", "f16c"})


def cpu_flags(cpuinfo_path: str = "/proc/cpuinfo") -> frozenset[str]:
    """The first processor's feature flags from ``cpuinfo_path``; empty where it is unreadable.

    Read from the file, not from numpy, because numpy must not be imported yet.
    """
    try:
        with open(cpuinfo_path, encoding="utf-8", errors="replace") as cpuinfo:
            for line in cpuinfo:
                key, _, value = line.partition(":")
                if key.strip() == "flags":
                    return frozenset(value.split())
    except OSError:
        pass
    return frozenset()


def portable_kernel_environment(
    environment: MutableMapping[str, str] | None = None, flags: frozenset[str] | None = None
) -> dict[str, str]:
    """The variables :func:`pin_portable_kernels` would add to ``environment``.

    Parameters
    ----------
    environment : mapping, optional
        The process environment to complete (default ``os.environ``).
    flags : frozenset of str, optional
        The CPU's feature flags (default: read by :func:`cpu_flags`).

    Returns
    -------
    dict
        Name → value of each portable-kernel variable not yet set; empty where
        ``OTMORPH_NATIVE_KERNELS`` is set to anything but ``0``, the CPU is
        not x86-64-v3 or numpy is older than 2.4 (those keep their own kernels
        and goldens).
    """
    environment = os.environ if environment is None else environment
    if environment.get(NATIVE_KERNELS_VARIABLE, "0") not in ("", "0"):
        return {}
    added = {
        name: value
        for name, value in PORTABLE_KERNEL_ENVIRONMENT.items()
        if name not in environment
    }
    if "NPY_DISABLE_CPU_FEATURES" in environment:  # numpy refuses both at once
        added.pop("NPY_ENABLE_CPU_FEATURES", None)
    # Checked only when something is missing: a workflow job inherits the variables, and
    # the numpy version from the package metadata costs about 75 ms a process start.
    if not added:
        return {}
    if not X86_64_V3_FLAGS <= (cpu_flags() if flags is None else flags):
        return {}
    if not _numpy_names_levels():
        return {}
    return added


def _numpy_names_levels() -> bool:
    """Whether the installed numpy (2.4 or later) names its dispatch targets X86_V3 etc.

    Read from the package metadata, because numpy must not be imported yet;
    an older numpy would refuse the name, so it keeps its own kernels.
    """
    from importlib import metadata

    try:
        major, minor = (int(part) for part in metadata.version("numpy").split(".")[:2])
    except (metadata.PackageNotFoundError, ValueError):
        return False
    return (major, minor) >= (2, 4)


def pin_portable_kernels(environment: MutableMapping[str, str] | None = None) -> dict[str, str]:
    """Add the portable-kernel variables to ``environment`` (default ``os.environ``).

    Returns the variables added. Effective for this process only if numpy has
    not been imported yet; always for the processes it starts.
    """
    environment = os.environ if environment is None else environment
    added = portable_kernel_environment(environment)
    environment.update(added)
    return added
