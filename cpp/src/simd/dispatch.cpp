// Run-time choice of the kernel set (see gridnav/simd.hpp).
#include <atomic>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "gridnav/simd.hpp"
#include "kernels.hpp"

namespace gridnav {
namespace detail {

namespace generic {
const KernelSet& kernel_set();
}
#ifdef GRIDNAV_HAVE_AVX2
namespace avx2 {
const KernelSet& kernel_set();
}
#endif

const KernelSet& kernels_generic() { return generic::kernel_set(); }

const KernelSet* kernels_avx2() {
#ifdef GRIDNAV_HAVE_AVX2
  static const bool supported = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  }();
  return supported ? &avx2::kernel_set() : nullptr;
#else
  return nullptr;
#endif
}

namespace {

const KernelSet* by_name(const std::string& name) {
  if (name == "auto") return kernels_avx2() ? kernels_avx2() : &kernels_generic();
  if (name == "generic") return &kernels_generic();
  if (name == "avx2") {
    if (!kernels_avx2())
      throw std::invalid_argument(
          "SIMD backend 'avx2' is not available: this build or CPU lacks AVX2 + FMA; use 'auto' or 'generic'");
    return kernels_avx2();
  }
  throw std::invalid_argument("SIMD backend must be 'auto', 'avx2' or 'generic', got '" + name + "'");
}

const KernelSet* from_environment() {
  const char* env = std::getenv("GRIDNAV_SIMD");
  try {
    return by_name(env && *env ? env : "auto");
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("environment variable GRIDNAV_SIMD: ") + e.what());
  }
}

std::atomic<const KernelSet*> active{nullptr};

}  // namespace

const KernelSet& kernels() {
  const KernelSet* set = active.load(std::memory_order_acquire);
  if (!set) {
    set = from_environment();
    active.store(set, std::memory_order_release);
  }
  return *set;
}

}  // namespace detail

std::vector<std::string> simd_backends() {
  std::vector<std::string> names;
  if (detail::kernels_avx2()) names.emplace_back("avx2");
  names.emplace_back("generic");
  return names;
}

std::string simd_backend() { return detail::kernels().name; }

void set_simd_backend(const std::string& name) {
  detail::active.store(detail::by_name(name), std::memory_order_release);
}

}  // namespace gridnav
