"""The same numbers on any x86-64 CPU with AVX2: the math libraries' CPU-specific kernels pinned.

OpenBLAS (numpy's and scipy's linear algebra) and numpy's own loops pick their kernels by the
CPU they find. Kernels for other instruction sets round differently, and a walk is sensitive
enough that a rounding difference grows: on this project's 2-core AMD EPYC, OpenBLAS's SSE3
kernels (``OPENBLAS_CORETYPE=Prescott``) moved a 4-step walk's ZMP by 5e-11 m, and the same code
has given other held-out outcomes on another machine (docs/results.md). So, before numpy loads,
on x86-64 CPUs with AVX2 and FMA:

- ``OPENBLAS_CORETYPE=Haswell``: the AVX2 kernels, which OpenBLAS also picks for AMD's Zen CPUs
  (the same numbers, bit for bit, as its own choice on the EPYC); an AVX-512 CPU would pick
  others.
- ``NPY_DISABLE_CPU_FEATURES``: numpy's AVX-512 loop groups off (an AVX2 CPU has none to turn
  off). numpy's other loops follow its X86_V3 group (AVX2, FMA, BMI1/2, F16C, LZCNT, MOVBE): a
  virtual CPU that hides one of these runs numpy's baseline loops, whatever is pinned here.

A variable that is already set is left as it is; on other CPUs nothing is set, and nothing once
numpy is loaded (a script that imports numpy before this package, as the benchmarks do, runs
with the libraries' own choice, in its worker processes too). `provenance()`
says what a run used (the main job's summary.json records it). Whether this makes an AVX-512
machine's numbers equal to an AVX2 machine's is not verified: no such machine is at hand.
"""

import ctypes
import glob
from importlib import metadata
import os
import platform
import sys
from typing import Dict, MutableMapping, Optional

#: What is pinned on x86-64 CPUs with AVX2 and FMA (variable -> value).
PINNED = {'OPENBLAS_CORETYPE': 'Haswell',
          'NPY_DISABLE_CPU_FEATURES': 'X86_V4 AVX512_ICL AVX512_SPR'}


def cpu_flags(cpuinfo_path: str = '/proc/cpuinfo') -> frozenset:
    """Return the first CPU's feature flags (empty where they cannot be read).

    Args:
        cpuinfo_path: the file to read them from (Linux's format).
    """
    try:
        with open(cpuinfo_path, encoding='utf-8', errors='replace') as f:
            for line in f:
                name, sep, value = line.partition(':')
                if sep and name.strip() == 'flags':
                    return frozenset(value.split())
    except OSError:
        pass
    return frozenset()


def pin(environ: MutableMapping[str, str] = os.environ, machine: str = '',
        flags: Optional[frozenset] = None) -> Dict[str, str]:
    """Set `PINNED` in `environ` where unset, on an x86-64 CPU with AVX2 and FMA; return it.

    Nothing is set on another CPU, once numpy is loaded, or for a variable already set; numpy's
    list of features to disable is left out where the user names the ones to enable
    (``NPY_ENABLE_CPU_FEATURES``: numpy refuses to load with both).

    Args:
        environ: the environment to set (the process's by default).
        machine: the CPU architecture (default `platform.machine()`).
        flags: the CPU's feature flags (default `cpu_flags()`).
    """
    if environ is os.environ and 'numpy' in sys.modules:
        return {}             # too late for this process: its workers must not differ from it
    machine = machine or platform.machine()
    if machine not in ('x86_64', 'AMD64'):
        return {}
    flags = cpu_flags() if flags is None else flags
    if not {'avx2', 'fma'} <= flags:
        return {}
    set_now = {k: v for k, v in PINNED.items() if k not in environ}
    if environ.get('NPY_ENABLE_CPU_FEATURES'):
        set_now.pop('NPY_DISABLE_CPU_FEATURES', None)
    environ.update(set_now)
    return set_now


def openblas_core() -> Optional[str]:
    """Return the kernels numpy's OpenBLAS runs with (e.g. 'Haswell'), or None if unknown."""
    try:
        import numpy
        found = glob.glob(os.path.join(os.path.dirname(numpy.__file__), os.pardir, 'numpy.libs',
                                       'libscipy_openblas64_*.so'))
        lib = ctypes.CDLL(found[0])        # already loaded by numpy: the same library
        lib.scipy_openblas_get_corename64_.restype = ctypes.c_char_p
        return lib.scipy_openblas_get_corename64_().decode()
    except (ImportError, IndexError, OSError, AttributeError):
        return None


def provenance() -> Dict[str, object]:
    """Return what a run's numbers depend on besides the code: CPU, kernels, library versions."""
    out: Dict[str, object] = {'machine': platform.machine(), 'python': platform.python_version(),
                              **{k: os.environ.get(k) for k in PINNED}}
    try:
        with open('/proc/cpuinfo', encoding='utf-8') as f:
            out['cpu'] = next((ln.split(':', 1)[1].strip() for ln in f
                               if ln.startswith('model name')), None)
    except OSError:
        out['cpu'] = None
    for name in ('numpy', 'scipy', 'pybullet', 'pin'):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    out['openblas_core'] = openblas_core()
    try:
        from numpy._core._multiarray_umath import __cpu_features__ as features
        out['numpy_cpu_features'] = sorted(k for k, on in features.items() if on)
    except ImportError:                 # another numpy layout: not recorded
        out['numpy_cpu_features'] = None
    return out
