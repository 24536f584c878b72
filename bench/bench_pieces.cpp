// Where one 30 x 30 network step goes: each piece of GridCellNetwork::step (FFT method) timed
// alone, with the SIMD kernel set in use, as a ratio to the whole step measured in the same run.
// Built with the library when configured with -DGRIDNAV_BUILD_BENCH=ON:
//   cmake -S . -B build/bench -DGRIDNAV_BUILD_BENCH=ON -DGRIDNAV_BUILD_TESTS=OFF
//   cmake --build build/bench && ./build/bench/bench/gridnav_bench_pieces [nx ny]
//   (GRIDNAV_SIMD=generic for the portable kernels)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "best_time.hpp"
#include "gridnav/network.hpp"
#include "gridnav/simd.hpp"
#include "gridnav/torus_fft.hpp"
#include "simd/kernels.hpp"  // the library's internal kernel set, for the pieces

int main(int argc, char** argv) {
  using namespace gridnav;
  const int nx = argc > 2 ? std::atoi(argv[1]) : 30, ny = argc > 2 ? std::atoi(argv[2]) : 30;
  const int reps = 20000, kTrials = 9;
  NetworkParams params;
  params.nx = nx;
  params.ny = ny;
  GridCellNetwork net(params);
  for (int k = 0; k < 300; ++k) net.step(Eigen::Vector2d::Zero());
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> angle(-kPi, kPi), unit(0.0, 1.0);
  std::vector<Eigen::Vector2d> shifts(4096);
  for (auto& u : shifts) {
    const double a = angle(rng), r = 0.05 * std::sqrt(unit(rng));
    u = {r * std::cos(a), r * std::sin(a)};
  }
  int next = 0;

  // Synthetic inputs of the right layouts for the FFT pieces (their cost does not depend on values).
  const TwistedTorusFft fft(nx, ny);
  const BatchedFft fft_x(nx);
  const int size = fft.buffer_size();
  AlignedVector a_re(size), a_im(size), b_re(size), b_im(size), c_re(size), c_im(size), tw_re(size), tw_im(size);
  AlignedVector mask(fft.pair_stride(), 1.0);
  for (AlignedVector* v : {&a_re, &a_im, &tw_re, &tw_im})
    for (double& x : *v) x = unit(rng);
  const auto& k = detail::kernels();

  struct Row {
    const char* piece;
    double us;
  };
  std::vector<Row> rows;
  const double t_step = best_us([&] { net.step(shifts[next++ & 4095]); }, reps, kTrials);
  rows.push_back({"whole step", t_step});
  int stride = 0;
  rows.push_back(
      {"kernel from the tables", best_us([&] { net.evaluate_kernel(shifts[next++ & 4095], &stride); }, reps, kTrials)});
  rows.push_back(
      {"forward transform (x pass, twiddle-transpose, y pass)",
       best_us([&] { fft.forward_padded(a_re.data(), a_im.data(), b_re.data(), b_im.data()); }, reps, kTrials)});
  rows.push_back({"  one x pass over the batch of rows",
                  best_us(
                      [&] {
                        fft_x.transform_padded(a_re.data(), a_im.data(), b_re.data(), b_im.data(), c_re.data(),
                                               c_im.data(), fft.y_stride() / detail::kLanes, -1);
                      },
                      reps, kTrials)});
  rows.push_back({"  twiddle-transpose",
                  best_us(
                      [&] {
                        k.transpose_twiddle({a_re.data(), a_im.data(), nx, fft.y_stride(), fft.y_stride()},
                                            {tw_re.data(), tw_im.data()},
                                            {b_re.data(), b_im.data(), fft.y_stride(), fft.x_stride(), fft.x_stride()});
                      },
                      reps, kTrials)});
  rows.push_back({"spectrum product (half spectrum)",
                  best_us(
                      [&] {
                        k.hermitian_product({a_re.data(), a_im.data(), ny, nx, fft.x_stride()}, 0.25,
                                            {b_re.data(), b_im.data(), ny, fft.half_stride(), fft.half_stride()});
                      },
                      reps, kTrials)});
  rows.push_back(
      {"Hermitian inverse transform",
       best_us([&] { fft.inverse_real_padded(a_re.data(), a_im.data(), b_re.data(), b_im.data()); }, reps, kTrials)});
  rows.push_back({"rectification and sum",
                  best_us(
                      [&] {
                        k.relu_unpack({a_re.data(), a_im.data(), nx, fft.pair_stride(), fft.pair_stride()}, 0.3, 0.05,
                                      {mask.data(), mask.data()},
                                      {b_re.data(), nx, 2 * fft.pair_stride(), fft.y_stride()});
                      },
                      reps, kTrials)});
  rows.push_back({"public activity() after a step (on demand)", best_us(
                                                                    [&] {
                                                                      net.step(shifts[next++ & 4095]);
                                                                      net.activity();
                                                                    },
                                                                    reps, kTrials) -
                                                                    t_step});

  std::printf("gridnav step pieces, %d x %d, kernels: %s, us (best of 9 x %d)\n\n", nx, ny, simd_backend().c_str(),
              reps);
  std::printf("| piece | us | share of the step |\n|---|---:|---:|\n");
  for (const Row& r : rows) std::printf("| %s | %.2f | %.2f |\n", r.piece, r.us, r.us / t_step);
  return 0;
}
