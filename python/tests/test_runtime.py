import platform

import pytest

import flowmotion
from flowmotion import runtime


def test_blas_is_reported_with_a_kind():
    blas = runtime.loaded_blas()
    assert blas["kind"] in {"openblas", "reference", "mkl", "blis", "unknown"}
    assert blas["library"] == "" or blas["library"].startswith("/")


def test_project_setup_installs_openblas():
    assert runtime.loaded_blas()["kind"] == "openblas", runtime.loaded_blas()


def test_threads_round_trip():
    before = runtime.threads()
    try:
        runtime.set_threads(1)
        assert runtime.threads() == 1
        runtime.set_threads(0)
        assert runtime.threads() >= 1
    finally:
        runtime.set_threads(before)


@pytest.mark.parametrize("bad", [-1, 1.5, "2", True])
def test_bad_thread_counts_are_rejected(bad):
    with pytest.raises((ValueError, TypeError)):
        runtime.set_threads(bad)


def test_threads_environment_variable_is_checked(monkeypatch):
    monkeypatch.setenv(runtime.THREADS_ENVIRONMENT_VARIABLE, "many")
    with pytest.raises(ValueError, match="FLOWMOTION_THREADS"):
        runtime.configure_from_environment()


def test_reference_blas_warning(monkeypatch):
    monkeypatch.setattr(runtime, "loaded_blas",
                        lambda: {"library": "/usr/lib/x86_64-linux-gnu/blas/libblas.so.3",
                                 "kind": "reference"})
    with pytest.warns(runtime.SlowBlasWarning, match="libopenblas0-openmp"):
        runtime.warn_if_reference_blas()


def _kernel_lists_bfloat16_instructions() -> bool:
    """avx512_bf16 or amx_bf16 among the flags of /proc/cpuinfo's first processor."""
    with open("/proc/cpuinfo") as cpuinfo:
        flags = next(line for line in cpuinfo if line.startswith("flags")).split(":", 1)[1].split()
    return "avx512_bf16" in flags or "amx_bf16" in flags


def test_native_bfloat16_agrees_with_the_cpu_flags():
    if platform.machine() in ("x86_64", "AMD64", "i686"):
        assert runtime.native_bfloat16() is _kernel_lists_bfloat16_instructions()
    else:
        assert runtime.native_bfloat16() is False


@pytest.mark.parametrize("native, line", [(True, "bfloat16: native"), (False, "bfloat16: emulated")])
def test_info_says_whether_bfloat16_is_native(monkeypatch, capsys, native, line):
    from flowmotion.cli import EXIT_OK, main

    monkeypatch.setattr(runtime, "native_bfloat16", lambda: native)
    assert main(["info"]) == EXIT_OK
    assert line in capsys.readouterr().out


def _run_python(code: str, **environment) -> str:
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k not in ("OMP_WAIT_POLICY", "LD_PRELOAD", "FLOWMOTION_NO_TCMALLOC")}
    env.update(environment)
    env["PYTHONPATH"] = os.path.dirname(os.path.dirname(flowmotion.__file__))
    return subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True,
                          text=True).stdout.strip()


def test_openmp_threads_wait_passively_unless_the_user_says_otherwise():
    read = "import os, flowmotion; print(os.environ['OMP_WAIT_POLICY'])"
    assert _run_python(read) == "PASSIVE"
    assert _run_python(read, OMP_WAIT_POLICY="ACTIVE") == "ACTIVE"


def test_heavy_commands_reexecute_under_tcmalloc():
    from flowmotion import allocator

    if allocator.tcmalloc_library() is None:
        pytest.fail("libtcmalloc-minimal4 is not installed: scripts/setup.sh installs it")
    code = ("from flowmotion import allocator; print(allocator.tcmalloc_loaded(), flush=True); "
            "allocator.reexec_with_tcmalloc(); print('after', allocator.tcmalloc_loaded())")
    # The first process reports False, re-executes, and its replacement reports True twice.
    assert _run_python(code).split("\n") == ["False", "True", "after True"]
    assert _run_python(code, FLOWMOTION_NO_TCMALLOC="1").split("\n") == ["False", "after False"]
