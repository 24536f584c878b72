// Implementation of KernelSet (see kernels.hpp), included once per instruction set by
// kernels_generic.cpp and kernels_avx2.cpp, with GRIDNAV_SIMD_NS naming the namespace,
// GRIDNAV_SIMD_NAME the set and GRIDNAV_SIMD_WIDE choosing the vector type (vector4.inl).  The
// kernels themselves are in fft_stages.inl (the FFT) and step_loops.inl (the other loops of a
// step).
//
// Rules for everything these files include, because the AVX2 copy must never be linked into
// baseline code: no standard library headers (only the compiler's intrinsics) and no inline
// function or template with external linkage: everything has internal linkage (an unnamed
// namespace) or lives in GRIDNAV_SIMD_NS; the kernels take raw pointers, ints and the plain view
// structs of kernels.hpp.  After a change, check that each object defines exactly one external
// symbol and no weak ones:
//   nm -C build/ctest/cpp/CMakeFiles/gridnav_core.dir/src/simd/kernels_avx2.cpp.o | grep -v ' [trdbn] '
// must list only gridnav::detail::avx2::kernel_set() (T) and at most memcpy / memset (U);
// scripts/check-simd-symbols.sh does this for both objects.
#include "kernels.hpp"

// 32-byte vectors passed between internal functions without AVX: no ABI is exposed.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

#include "fft_stages.inl"
#include "step_loops.inl"
#include "vector4.inl"

namespace gridnav::detail::GRIDNAV_SIMD_NS {
namespace {

constexpr KernelSet kSet = {
    GRIDNAV_SIMD_NAME, fft, transpose_twiddle, hermitian_product, untwiddle_pack, relu_unpack, kernel_from_tables,
    transpose_scale,   dot4};

}  // namespace

const KernelSet& kernel_set() { return kSet; }

}  // namespace gridnav::detail::GRIDNAV_SIMD_NS
