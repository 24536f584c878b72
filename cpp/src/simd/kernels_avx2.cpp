// KernelSet compiled with -mavx2 -mfma (see cpp/CMakeLists.txt); used only when the CPU has both.
#define GRIDNAV_SIMD_NS avx2
#define GRIDNAV_SIMD_NAME "avx2"
#define GRIDNAV_SIMD_WIDE 1
#include "kernels_impl.inl"
