// glibc's scalar maths under distinct names, declared with their libmvec vector variants, for the
// batched kernels of sim and env (docs/build_and_speed.md §1): distinct names stop GCC fusing sin
// and cos into one sincos call (which it cannot vectorise); the simd attribute lets it call libmvec
// inside `omp simd` loops. Include only in translation units compiled with HYPERRL_SIMD_FLAGS
// (-fopenmp-simd -fno-math-errno; never -ffast-math, which breaks NaN detection).
#pragma once

extern "C" {
#define HYPERRL_VMATH __attribute__((simd("notinbranch"), const, nothrow, leaf))
HYPERRL_VMATH double hyperrl_vsin(double) __asm__("sin");
HYPERRL_VMATH double hyperrl_vcos(double) __asm__("cos");
HYPERRL_VMATH double hyperrl_vexp(double) __asm__("exp");
HYPERRL_VMATH double hyperrl_vlog(double) __asm__("log");
HYPERRL_VMATH double hyperrl_vasin(double) __asm__("asin");
HYPERRL_VMATH double hyperrl_vatan2(double, double) __asm__("atan2");
#undef HYPERRL_VMATH
}
