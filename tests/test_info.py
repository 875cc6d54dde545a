"""``info``: the machine's numerics that key cached evaluation records."""

from paper_repro import info

CPUINFO = """processor\t: 0
model name\t: AMD EPYC
flags\t\t: fpu sse sse2 ssse3 fma sse4_1 avx avx2 hypervisor avx512f avx512bw lahf_lm
processor\t: 1
flags\t\t: fpu sse sse2
"""


def test_vector_flags_are_the_first_cpus_vector_instructions_sorted():
    assert info.vector_flags(CPUINFO) == ["avx", "avx2", "avx512bw", "avx512f", "fma", "sse", "sse2", "sse4_1",
                                          "ssse3"]
    assert info.vector_flags("Features\t: fp asimd sve evtstrm\n") == ["asimd", "sve"]  # an ARM machine
    assert info.vector_flags("model name : something\n") == []


def test_numerics_name_the_versions_and_the_machine():
    found = info.numerics()
    assert found["versions"]["numpy"] == info.versions()["numpy"] and found["machine"]
    assert found == info.numerics()  # the same machine, the same key
