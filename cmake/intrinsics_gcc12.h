// Included before every source file (CMakeLists.txt) when GCC 12 builds with AVX-512: GCC 12's
// own AVX-512 intrinsics (the casts and unpacks Eigen's kernels use) warn falsely that their
// internal placeholder `__Y` may be used uninitialised (GCC bug 105593, fixed in GCC 13). The
// warning is located inside the intrinsics header, so including it here once, with the two
// warnings off for its lines only, silences exactly those and nothing in this project.
#pragma once
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#pragma GCC diagnostic pop
