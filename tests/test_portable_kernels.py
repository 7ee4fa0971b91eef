"""numpy's and OpenBLAS's kernels pinned to x86-64-v3 on import, so machines agree bit for bit."""

import json
import os
import subprocess
import sys

import pytest

from otmorph.portable_kernels import (
    NATIVE_KERNELS_VARIABLE,
    PORTABLE_KERNEL_ENVIRONMENT,
    X86_64_V3_FLAGS,
    cpu_flags,
    pin_portable_kernels,
    portable_kernel_environment,
)
from tests.conftest import ROOT

# What a fresh process reports: its numpy SIMD levels, the pinned variables, the fingerprint.
PROBE = """
import json, os, sys
sys.path.insert(0, {root!r})
{first}
import numpy as np
from tests.goldens import machine_fingerprint
features = np._core._multiarray_umath.__cpu_features__
print(json.dumps({{
    "v4": bool(features.get("X86_V4")),
    "variables": {{name: os.environ.get(name) for name in {names!r}}},
    "fingerprint": machine_fingerprint(),
}}))
"""


def probe(first: str, environment: dict[str, str]) -> dict:
    """Run PROBE in a fresh interpreter with ``environment`` (``first`` runs before numpy)."""
    code = PROBE.format(root=str(ROOT), first=first, names=sorted(PORTABLE_KERNEL_ENVIRONMENT))
    result = subprocess.run(
        [sys.executable, "-c", code], env=environment, capture_output=True, text=True, check=True
    )
    return json.loads(result.stdout)


def clean_environment() -> dict[str, str]:
    pinned = set(PORTABLE_KERNEL_ENVIRONMENT) | {NATIVE_KERNELS_VARIABLE}
    return {name: value for name, value in os.environ.items() if name not in pinned}


def test_cpu_flags_are_read_from_the_first_processor(tmp_path):
    cpuinfo = tmp_path / "cpuinfo"
    cpuinfo.write_text(
        "processor\t: 0\nflags\t\t: fpu avx avx2 fma\n\nprocessor\t: 1\nflags\t\t: fpu\n"
    )
    assert cpu_flags(str(cpuinfo)) == {"fpu", "avx", "avx2", "fma"}
    assert cpu_flags(str(tmp_path / "missing")) == frozenset()


def test_the_variables_are_added_only_where_the_cpu_has_them_and_nobody_chose_otherwise():
    v3 = X86_64_V3_FLAGS | {"avx512f"}
    assert portable_kernel_environment({}, v3) == PORTABLE_KERNEL_ENVIRONMENT
    assert portable_kernel_environment({}, v3 - {"avx2"}) == {}
    assert portable_kernel_environment({NATIVE_KERNELS_VARIABLE: "1"}, v3) == {}
    assert portable_kernel_environment({NATIVE_KERNELS_VARIABLE: "0"}, v3)
    chosen = portable_kernel_environment({"OPENBLAS_CORETYPE": "SkylakeX"}, v3)
    assert "OPENBLAS_CORETYPE" not in chosen and "NPY_ENABLE_CPU_FEATURES" in chosen
    # numpy refuses NPY_ENABLE_CPU_FEATURES beside a NPY_DISABLE_CPU_FEATURES of the user's
    assert "NPY_ENABLE_CPU_FEATURES" not in portable_kernel_environment(
        {"NPY_DISABLE_CPU_FEATURES": "X86_V4"}, v3
    )
    with pytest.MonkeyPatch.context() as patch:  # an older numpy would refuse X86_V3
        patch.setattr("otmorph.portable_kernels._numpy_names_levels", lambda: False)
        assert portable_kernel_environment({}, v3) == {}
    environment = {}
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr("otmorph.portable_kernels.cpu_flags", lambda: v3)
        assert pin_portable_kernels(environment) == PORTABLE_KERNEL_ENVIRONMENT
        assert environment == PORTABLE_KERNEL_ENVIRONMENT
        assert pin_portable_kernels(environment) == {}


@pytest.mark.skipif(not X86_64_V3_FLAGS <= cpu_flags(), reason="the CPU is not x86-64-v3")
def test_importing_otmorph_first_pins_the_kernels_of_the_process_and_its_children():
    pinned = probe("import otmorph", clean_environment())
    assert pinned["variables"] == PORTABLE_KERNEL_ENVIRONMENT
    assert pinned["v4"] is False  # AVX-512 kernels off, on an AVX-512 machine too
    # the same kernels as a process given the variables explicitly, and as this one
    explicit = probe("", {**clean_environment(), **PORTABLE_KERNEL_ENVIRONMENT})
    assert explicit["fingerprint"] == pinned["fingerprint"]
    from tests.goldens import machine_fingerprint

    assert machine_fingerprint() == pinned["fingerprint"]
    native = probe("import otmorph", {**clean_environment(), NATIVE_KERNELS_VARIABLE: "1"})
    assert native["variables"] == dict.fromkeys(PORTABLE_KERNEL_ENVIRONMENT)
