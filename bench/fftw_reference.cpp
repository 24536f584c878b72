// Reference timing of our twisted-torus FFT against FFTW, measured in the same run.
// Not part of the build (FFTW is GPL; gridnav does not link it).  To run:
//   apt-get install libfftw3-dev
//   g++ -std=c++17 -O3 -DNDEBUG -DGRIDNAV_HAVE_AVX2=1 -Icpp/include -c cpp/src/simd/kernels_avx2.cpp \
//       -mavx2 -mfma -ffp-contract=fast -o /tmp/kernels_avx2.o
//   g++ -std=c++17 -O3 -DNDEBUG -DGRIDNAV_HAVE_AVX2=1 -Icpp/include -I/usr/include/eigen3 \
//       bench/fftw_reference.cpp cpp/src/torus_fft.cpp cpp/src/simd/dispatch.cpp \
//       cpp/src/simd/kernels_generic.cpp /tmp/kernels_avx2.o -lfftw3 -o /tmp/fftw_reference
//   /tmp/fftw_reference [nx ny]      (GRIDNAV_SIMD=generic for the portable kernels)
#include <fftw3.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "best_time.hpp"
#include "gridnav/simd.hpp"
#include "gridnav/torus_fft.hpp"

int main(int argc, char** argv) {
  const int nx = argc > 2 ? std::atoi(argv[1]) : 30, ny = argc > 2 ? std::atoi(argv[2]) : 30;
  const int n = nx * ny, reps = 20000;
  fftw_complex* z = fftw_alloc_complex(n);
  fftw_plan plan2d = fftw_plan_dft_2d(nx, ny, z, z, FFTW_FORWARD, FFTW_MEASURE);
  double* re = fftw_alloc_real(n);
  double* im = fftw_alloc_real(n);
  fftw_iodim dim_x{nx, ny, ny}, how_x{ny, 1, 1}, dim_y{ny, 1, 1}, how_y{nx, ny, ny};
  fftw_plan px = fftw_plan_guru_split_dft(1, &dim_x, 1, &how_x, re, im, re, im, FFTW_MEASURE);
  fftw_plan py = fftw_plan_guru_split_dft(1, &dim_y, 1, &how_y, re, im, re, im, FFTW_MEASURE);
  for (int i = 0; i < n; ++i) {
    z[i][0] = re[i] = std::sin(i);
    z[i][1] = im[i] = std::cos(0.3 * i);
  }

  // Ours on its padded layouts (what a network step runs; the unpadded wrappers add copies).
  gridnav::TwistedTorusFft ours(nx, ny);
  const int size = ours.buffer_size();
  gridnav::AlignedVector ore(size, 0.0), oim(size, 0.0), zre(size, 0.0), zim(size, 0.0), qre(size), qim(size);
  for (int ix = 0; ix < nx; ++ix)
    for (int iy = 0; iy < ny; ++iy) {
      ore[ix * ours.y_stride() + iy] = std::sin(ix * ny + iy);
      oim[ix * ours.y_stride() + iy] = std::cos(0.3 * (ix * ny + iy));
    }

  const double t_fftw = best_us(
      [&] {
        fftw_execute(plan2d);
        z[0][0] *= 0.5;
      },
      reps, 7);
  const double t_split = best_us(
      [&] {
        fftw_execute_split_dft(px, re, im, re, im);
        fftw_execute_split_dft(py, re, im, re, im);
        re[0] *= 0.5;
      },
      reps, 7);
  const double t_fwd = best_us([&] { ours.forward_padded(ore.data(), oim.data(), zre.data(), zim.data()); }, reps, 7);
  const double t_inv =
      best_us([&] { ours.inverse_real_padded(zre.data(), zim.data(), qre.data(), qim.data()); }, reps, 7);

  std::printf("%d x %d, us per transform (best of 7 x %d), ratio to FFTW 2-D interleaved; gridnav kernels: %s\n", nx,
              ny, reps, gridnav::simd_backend().c_str());
  std::printf("| transform | us | ratio |\n|---|---:|---:|\n");
  std::printf("| FFTW 2-D complex, interleaved (plain torus) | %.2f | 1.00 |\n", t_fftw);
  std::printf("| FFTW 1-D x then y, split re/im (plain torus) | %.2f | %.2f |\n", t_split, t_split / t_fftw);
  std::printf("| gridnav twisted forward (twiddle, transpose) | %.2f | %.2f |\n", t_fwd, t_fwd / t_fftw);
  std::printf("| gridnav twisted Hermitian inverse | %.2f | %.2f |\n", t_inv, t_inv / t_fftw);
  fftw_destroy_plan(plan2d);
  fftw_destroy_plan(px);
  fftw_destroy_plan(py);
  fftw_free(z);
  fftw_free(re);
  fftw_free(im);
  return 0;
}
