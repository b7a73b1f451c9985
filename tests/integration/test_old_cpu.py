"""The installed extension runs on a CPU without AVX, and gives the same bits there.

The batch kernels pick their instruction set at run time (pulp: AVX-512, AVX2 + FMA, or one
lane), so one wheel must run on any x86-64 CPU. This runs the interpreter under
qemu's user-mode emulator as an Intel Nehalem (SSE4.2, no AVX, the oldest CPU numpy 2 still
supports), where an AVX instruction raises SIGILL, and compares the batched and single calls
bit for bit with the same calls on this machine.

Needs `qemu-x86_64` (Debian: qemu-user); `.ci/run` installs it, and under CI=true a missing
emulator fails the test instead of skipping it.
"""

import os
import platform
import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest

SCRIPT = textwrap.dedent(
    """
    import sys
    import numpy as np
    import tdcr
    from numpy._core._multiarray_umath import __cpu_features__ as cpu

    rng = np.random.default_rng(7)
    res = {"avx": np.array([cpu["AVX"], cpu["AVX2"]])}
    for m in (1, 3, 6):
        robot = tdcr.Robot.uniform(m, 0.2, 0.015)
        q = np.empty((37, 2 * m))  # 9 groups of 4 lanes and a remainder
        q[:, 0::2] = rng.uniform(-2.0, 30.0, (37, m))
        q[:, 1::2] = rng.uniform(-4.0, 4.0, (37, m))
        res[f"forward{m}"] = robot.forward(q)
        res[f"jacobian{m}"] = robot.jacobian(q)
        res[f"body{m}"] = robot.jacobian(q, kind="body")
        res[f"single{m}"] = np.stack([robot.jacobian(x) for x in q])
        res[f"lengths{m}"] = robot.tendon_lengths(q)
    np.savez(sys.argv[1], **res)
    """
)


def emulator() -> str:
    if platform.system() != "Linux" or platform.machine() != "x86_64":
        pytest.skip("the check emulates an older x86-64 CPU")
    qemu = shutil.which("qemu-x86_64")
    if qemu is None:
        if os.environ.get("CI"):
            pytest.fail("qemu-x86_64 is missing: .ci/run installs Debian's qemu-user")
        pytest.skip("qemu-x86_64 not installed (Debian: apt-get install qemu-user)")
    return qemu


# numpy's bundled OpenBLAS (scipy-openblas 0.3.31) picks its kernels at import time, and under
# `qemu-x86_64 -cpu Nehalem` on some hosts it picks Haswell's ("Core: Haswell" with
# OPENBLAS_VERBOSE=2), whose AVX dies with SIGILL in numpy's import-time dot product, before
# tdcr is loaded. OpenBLAS's own override names the emulated CPU; tdcr uses no BLAS.
EMULATED_ENV = {"OPENBLAS_CORETYPE": "Nehalem"}


def run(tmp_path, name, prefix, env=None):
    script = tmp_path / "calls.py"
    script.write_text(SCRIPT)
    out = tmp_path / f"{name}.npz"
    full_env = {**os.environ, **(env or {})}
    cmd = [*prefix, sys.executable, str(script), str(out)]
    subprocess.run(cmd, check=True, timeout=600, env=full_env)
    return np.load(out)


def test_the_extension_runs_without_avx_and_matches_bit_for_bit(tmp_path):
    qemu = emulator()
    old = run(tmp_path, "nehalem", [qemu, "-cpu", "Nehalem"], EMULATED_ENV)
    here = run(tmp_path, "here", [])
    assert not old["avx"].any(), "the emulated CPU must not report AVX"
    assert set(old.files) == set(here.files)
    for k in here.files:
        if k == "avx":
            continue
        assert np.array_equal(old[k].view(np.int64), here[k].view(np.int64)), k
    for m in (1, 3, 6):  # and the batch is the loop of single calls, on both
        assert np.array_equal(here[f"jacobian{m}"].view(np.int64), here[f"single{m}"].view(np.int64))


LEVEL = textwrap.dedent(
    """
    import importlib.machinery, importlib.util, sys
    loader = importlib.machinery.ExtensionFileLoader("tdcr._core", sys.argv[1])
    spec = importlib.util.spec_from_file_location("tdcr._core", sys.argv[1], loader=loader)
    core = importlib.util.module_from_spec(spec)
    loader.exec_module(core)
    print(core.build_info()["simd"])
    """
)


def test_info_reports_the_level_dispatch_chose_on_each_cpu():
    """`python -m tdcr info` names the instruction set pulp's dispatch picks: one lane on a
    CPU without AVX, AVX2 + FMA on a Haswell (qemu emulates no AVX-512). The installed
    extension is loaded alone (no numpy, which is slow to import under emulation)."""
    qemu = emulator()
    from tdcr import _core

    for cpu, level in (("Nehalem", "scalar"), ("Haswell", "x86-v3")):
        out = subprocess.run(
            [qemu, "-cpu", cpu, sys.executable, "-c", LEVEL, _core.__file__],
            capture_output=True,
            text=True,
            timeout=300,
            check=True,
        )
        assert out.stdout.strip() == level, cpu


def test_the_emulator_does_refuse_avx(tmp_path):
    """The check above is only as good as the emulator's refusal of AVX: an AVX instruction
    under `-cpu Nehalem` must kill the process with SIGILL."""
    qemu = emulator()
    if shutil.which("gcc") is None:
        pytest.skip("gcc not installed")
    src = tmp_path / "avx.c"
    src.write_text(
        "#include <immintrin.h>\n#include <stdio.h>\n"
        "int main(void) { volatile double a = 1.5; __m256d v = _mm256_set1_pd(a);\n"
        "  v = _mm256_add_pd(v, v); double o[4]; _mm256_storeu_pd(o, v);\n"
        '  printf("%f\\n", o[0]); return 0; }\n'
    )
    exe = tmp_path / "avx"
    subprocess.run(["gcc", "-O1", "-mavx", str(src), "-o", str(exe)], check=True)
    here = subprocess.run([str(exe)], capture_output=True, text=True)
    if here.returncode != 0:
        pytest.skip("this machine has no AVX itself")
    old = subprocess.run([qemu, "-cpu", "Nehalem", str(exe)], capture_output=True, text=True)
    assert old.returncode != 0 and "3.0" not in old.stdout
