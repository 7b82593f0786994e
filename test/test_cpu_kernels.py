"""The math kernels are pinned on AVX2 CPUs before numpy loads, and a run records what it used."""

import json
import os
import subprocess
import sys

from biped_sim.runtime import cpu_kernels

AVX2 = frozenset({'sse2', 'avx', 'avx2', 'fma'})


def test_an_avx2_cpu_gets_the_pinned_kernels_and_a_set_variable_stays():
    env = {}
    assert cpu_kernels.pin(env, 'x86_64', AVX2) == cpu_kernels.PINNED
    assert env == cpu_kernels.PINNED
    own = {'OPENBLAS_CORETYPE': 'SkylakeX'}
    assert cpu_kernels.pin(own, 'x86_64', AVX2) == {
        'NPY_DISABLE_CPU_FEATURES': cpu_kernels.PINNED['NPY_DISABLE_CPU_FEATURES']}
    assert own['OPENBLAS_CORETYPE'] == 'SkylakeX'
    enabling = {'NPY_ENABLE_CPU_FEATURES': 'X86_V3'}    # numpy refuses both lists at once
    assert cpu_kernels.pin(enabling, 'x86_64', AVX2) == {'OPENBLAS_CORETYPE': 'Haswell'}
    assert 'NPY_DISABLE_CPU_FEATURES' not in enabling


def test_other_cpus_are_left_alone():
    for machine, flags in (('x86_64', frozenset({'sse2', 'avx'})), ('aarch64', AVX2),
                           ('x86_64', frozenset())):
        env = {}
        assert cpu_kernels.pin(env, machine, flags) == {} and env == {}


def test_cpu_flags_reads_the_first_cpu_and_tolerates_no_cpuinfo(tmp_path):
    info = tmp_path / 'cpuinfo'
    info.write_text('processor\t: 0\nflags\t\t: fpu sse2 avx2 fma\n\nflags\t\t: other\n')
    assert cpu_kernels.cpu_flags(str(info)) == frozenset({'fpu', 'sse2', 'avx2', 'fma'})
    info.write_bytes(b'flags\n\xff\xfe garbage\nflags : avx2\n')      # no colon, not UTF-8
    assert cpu_kernels.cpu_flags(str(info)) == frozenset({'avx2'})
    assert cpu_kernels.cpu_flags(str(tmp_path / 'missing')) == frozenset()


def test_importing_the_package_pins_the_kernels_before_numpy_loads():
    env = {k: v for k, v in os.environ.items() if k not in cpu_kernels.PINNED}
    code = ('import biped_control, json; from biped_sim.runtime import cpu_kernels; import numpy; '
            'print(json.dumps(cpu_kernels.provenance()))')
    # -W error: numpy only warns of a feature name it does not know.
    out = subprocess.run([sys.executable, '-W', 'error::ImportWarning', '-c', code], env=env,
                         capture_output=True, text=True, check=True).stdout
    seen = json.loads(out)
    assert seen['numpy'] and seen['pin'] and seen['machine']
    if cpu_kernels.pin({}, seen['machine'], cpu_kernels.cpu_flags()):     # a pinned CPU
        assert seen['OPENBLAS_CORETYPE'] == 'Haswell' and seen['openblas_core'] == 'Haswell'
        groups = cpu_kernels.PINNED['NPY_DISABLE_CPU_FEATURES'].split()
        assert not set(groups) & set(seen['numpy_cpu_features'])
    else:
        assert seen['OPENBLAS_CORETYPE'] is None


def test_a_process_that_loaded_numpy_first_is_left_as_it_is():
    env = {k: v for k, v in os.environ.items() if k not in cpu_kernels.PINNED}
    code = 'import numpy, biped_sim, os; print(os.environ.get("OPENBLAS_CORETYPE"))'
    out = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == 'None'
