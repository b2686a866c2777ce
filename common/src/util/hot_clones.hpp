#pragma once
// TELEOP_HOT_CLONES before a hot numeric function compiles it twice, for the x86-64
// baseline and for x86-64-v3 (AVX2, FMA, three-operand VEX forms), and picks the version
// when the program loads (GCC's target_clones: an ifunc resolved once; a call costs one
// indirect jump). The build keeps targeting the baseline, so the binaries run on any x86-64 CPU.
// Where FMA is used the last bits of a result can differ from the baseline's; the
// results agree to round-off, not bitwise, across CPUs. Empty elsewhere (other compilers
// or architectures, or TELEOP_NO_CLONES defined), and under ThreadSanitizer: the ifunc
// resolver runs while the dynamic loader relocates the program, before the TSan runtime
// is initialised, and g++ instruments it anyway (every TSan test binary crashed in
// apply_rules<9>'s resolver, docs/testing.md).
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__ELF__) && \
    !defined(TELEOP_NO_CLONES) && !defined(__SANITIZE_THREAD__)
#define TELEOP_HOT_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define TELEOP_HOT_CLONES
#endif
