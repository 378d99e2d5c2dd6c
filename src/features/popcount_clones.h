// Function multi-versioning for the popcount loops of binary descriptors (matching, vocabulary
// descent and clustering): one clone for CPUs with POPCNT, one for the x86-64 baseline.
#pragma once

// The x86-64 baseline has no POPCNT instruction, and __builtin_popcountll without it is a slow
// library call (4x slower matching); the hot loops get a POPCNT clone, picked at load time by an
// ifunc resolver. Not under ThreadSanitizer: the resolver runs while the dynamic loader
// relocates the binary, before the TSan runtime is initialised, and its instrumented code
// crashes there (every test binary segfaulted at start).
#if defined(__x86_64__) && defined(__has_attribute)
#if __has_attribute(target_clones)
#define GEOFLOW_HAS_POPCNT_CLONES 1
#endif
#endif
#if defined(__SANITIZE_THREAD__)
#undef GEOFLOW_HAS_POPCNT_CLONES
#endif
#if defined(__has_feature)
#if __has_feature(thread_sanitizer)
#undef GEOFLOW_HAS_POPCNT_CLONES
#endif
#endif

#ifdef GEOFLOW_HAS_POPCNT_CLONES
#define GEOFLOW_POPCNT_CLONES __attribute__((target_clones("popcnt", "default")))
#else
#define GEOFLOW_POPCNT_CLONES
#endif

// Member functions too, except with clang 14, which emits no resolver for cloned members.
#if defined(GEOFLOW_HAS_POPCNT_CLONES) && !defined(__clang__)
#define GEOFLOW_POPCNT_MEMBER_CLONES GEOFLOW_POPCNT_CLONES
#else
#define GEOFLOW_POPCNT_MEMBER_CLONES
#endif
