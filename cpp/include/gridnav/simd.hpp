// Which vectorized kernel set the FFT path of GridCellNetwork runs on.
//
// The hot loops are compiled for the baseline instruction set and, on x86-64 with GCC or Clang,
// also for AVX2 + FMA; the fastest one the CPU supports is used.  The sets compute the same
// function; results differ only by rounding (FMA contracts a * b + c), about 1e-16 relative.
#pragma once

#include <string>
#include <vector>

namespace gridnav {

// Kernel sets this build can run on this CPU, fastest first: {"avx2", "generic"} or {"generic"}.
std::vector<std::string> simd_backends();

// The set in use.  Chosen at first use from the GRIDNAV_SIMD environment variable ("auto",
// "avx2" or "generic"; unset means "auto": the fastest available).
std::string simd_backend();

// Selects "auto", "avx2" or "generic" for the whole process, e.g. to get bit-identical results
// on machines with different CPUs.  Throws std::invalid_argument naming the accepted values for
// an unknown name or one this CPU cannot run.  Call it while no network is stepping.
void set_simd_backend(const std::string& name);

}  // namespace gridnav
