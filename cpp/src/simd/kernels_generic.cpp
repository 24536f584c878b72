// KernelSet for the instruction set the library is compiled for (SSE2 on portable x86-64).
#define GRIDNAV_SIMD_NS generic
#define GRIDNAV_SIMD_NAME "generic"
#define GRIDNAV_SIMD_WIDE 0
#include "kernels_impl.inl"
