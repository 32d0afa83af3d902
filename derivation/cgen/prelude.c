/* Template: the start of every generated <v>.c, after its #include "<v>.h" (see
 * template.py). This comment is not copied.
 */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

/* 512-bit vectors pay off in the ensemble blocks only (measured; the scalar RK4
   loop is faster without them), so they are asked for per function */
#if defined(__GNUC__) && !defined(__clang__) && defined(__AVX512F__)
#define GEARSYM_WIDE __attribute__((target("prefer-vector-width=512")))
#else
#define GEARSYM_WIDE
#endif

