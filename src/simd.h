/*
 * simd.h - BRKI_HOT, the mark of a hot loop compiled twice (plain and
 * AVX2, one picked at load time), and BRKI_CLONES, defined where that is
 * done. Not installed; included by the files with such loops
 * (dt_manhattan.c, similarity.c, mask.c, the io classification).
 */
#ifndef BRK_SIMD_H
#define BRK_SIMD_H

/* Vector versions of the hot loops, picked at load time where the
 * toolchain can (GNU ifunc): plain code for any x86-64, and AVX2. The
 * arithmetic is the same in both, so are the results, bit for bit. Build
 * with -DBRK_NO_CLONES (or the older -DBRK_DT_NO_CLONES) for the plain
 * code alone. Sanitizer builds get it too: an instrumented ifunc resolver
 * runs during relocation, before the sanitizer runtime is up, and crashes
 * the process at load. BRKI_CLONES is defined where the clones are made. */
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define BRKI_NO_CLONES 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define BRKI_NO_CLONES 1
#endif
#endif
#if defined(__GNUC__) && defined(__x86_64__) && defined(__linux__) &&      \
    defined(__GLIBC__) && !defined(BRKI_NO_CLONES) &&                       \
    !defined(BRK_NO_CLONES) && !defined(BRK_DT_NO_CLONES) &&                \
    (defined(__clang__) ? __clang_major__ >= 14 : __GNUC__ >= 6)
#define BRKI_CLONES 1
#endif
/* A function with an AVX2 clone, vectorized (gcc vectorizes at -O2 only
 * the cheapest loops). */
#ifdef BRKI_CLONES
#if defined(__clang__) /* vectorizes at -O2 by itself */
#define BRKI_HOT __attribute__((target_clones("avx2", "default")))
#else
#define BRKI_HOT                                                           \
    __attribute__((target_clones("avx2", "default"), optimize("tree-vectorize")))
#endif
#else
#define BRKI_HOT
#endif

#endif /* BRK_SIMD_H */
