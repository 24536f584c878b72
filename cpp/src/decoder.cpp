#include "gridnav/decoder.hpp"

#include "gridnav/constants.hpp"
#include "simd/kernels.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace gridnav {

BumpDecoder::BumpDecoder(const SheetGeometry& sheet, int xmajor_stride)
    : nx_(sheet.nx()), ny_(sheet.ny()), xmajor_stride_(xmajor_stride) {
  if (xmajor_stride != 0 && xmajor_stride < ny_)
    throw std::invalid_argument("xmajor_stride must be 0 or >= ny = " + std::to_string(ny_) + ", got " +
                                std::to_string(xmajor_stride));
  const int n = sheet.size();
  cos1_.resize(n);
  sin1_.resize(n);
  cos2_.resize(n);
  sin2_.resize(n);
  for (int l = 0; l < n; ++l) {
    const Eigen::Vector2d s = SheetGeometry::to_lattice(sheet.cell_positions().row(l).transpose());
    cos1_[l] = std::cos(2.0 * kPi * s.x());
    sin1_[l] = std::sin(2.0 * kPi * s.x());
    cos2_[l] = std::cos(2.0 * kPi * s.y());
    sin2_[l] = std::sin(2.0 * kPi * s.y());
  }
  if (xmajor_stride_ > 0) {
    const Eigen::Index size = static_cast<Eigen::Index>(nx_) * xmajor_stride_;
    for (Eigen::VectorXd* t : {&xcos1_, &xsin1_, &xcos2_, &xsin2_}) t->setZero(size);
    for (int iy = 0; iy < ny_; ++iy)
      for (int ix = 0; ix < nx_; ++ix) {
        const int l = iy * nx_ + ix, x = ix * xmajor_stride_ + iy;
        xcos1_[x] = cos1_[l];
        xsin1_[x] = sin1_[l];
        xcos2_[x] = cos2_[l];
        xsin2_[x] = sin2_[l];
      }
  }
}

Eigen::Vector2d BumpDecoder::phase_xmajor(const double* activity) const {
  if (xmajor_stride_ <= 0) throw std::logic_error("phase_xmajor needs a decoder built with xmajor_stride > 0");
  // The four population sums in one vectorized pass over the activity.
  const double* tables[4] = {xcos1_.data(), xsin1_.data(), xcos2_.data(), xsin2_.data()};
  double sums[4];
  detail::kernels().dot4(activity, tables, xcos1_.size(), sums);
  const double c1 = sums[0], s1 = sums[1], c2 = sums[2], s2 = sums[3];
  const double phi1 = std::atan2(s1, c1);
  const double phi2 = std::atan2(s2, c2);
  return SheetGeometry::from_lattice({phi1 / (2.0 * kPi), phi2 / (2.0 * kPi)});
}

Eigen::Vector2d BumpDecoder::phase(const Eigen::Ref<const Eigen::VectorXd>& a) const {
  if (a.size() != cos1_.size())
    throw std::invalid_argument("activity must have N = " + std::to_string(cos1_.size()) + " elements");
  const double phi1 = std::atan2(a.dot(sin1_), a.dot(cos1_));
  const double phi2 = std::atan2(a.dot(sin2_), a.dot(cos2_));
  return SheetGeometry::from_lattice({phi1 / (2.0 * kPi), phi2 / (2.0 * kPi)});
}

Eigen::Vector2d BumpDecoder::coherence(const Eigen::Ref<const Eigen::VectorXd>& a) const {
  const double total = a.sum();
  return {std::hypot(a.dot(cos1_), a.dot(sin1_)) / total, std::hypot(a.dot(cos2_), a.dot(sin2_)) / total};
}

Eigen::Vector2d BumpDecoder::displacement(const Eigen::Vector2d& p_from, const Eigen::Vector2d& p_to) {
  return SheetGeometry::nearest_image(p_to - p_from);
}

int BumpDecoder::bump_count(const Eigen::Ref<const Eigen::VectorXd>& a, double threshold) const {
  const int n = nx_ * ny_;
  if (a.size() != n) throw std::invalid_argument("activity must have N = " + std::to_string(n) + " elements");
  const double cut = threshold * a.maxCoeff();
  std::vector<int> label(n, -1);
  std::vector<int> stack;
  int count = 0;
  for (int start = 0; start < n; ++start) {
    if (label[start] >= 0 || !(a[start] > cut)) continue;
    label[start] = count;
    stack.push_back(start);
    while (!stack.empty()) {
      const int l = stack.back();
      stack.pop_back();
      const int ix = l % nx_, iy = l / nx_;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          int jx = ix + dx, jy = iy + dy;
          // Crossing the top or bottom edge moves half the sheet sideways (a2 = (nx/2, ny) cells).
          if (jy >= ny_) {
            jy -= ny_;
            jx -= nx_ / 2;
          }
          if (jy < 0) {
            jy += ny_;
            jx += nx_ / 2;
          }
          jx = ((jx % nx_) + nx_) % nx_;
          const int m = jy * nx_ + jx;
          if (label[m] < 0 && a[m] > cut) {
            label[m] = count;
            stack.push_back(m);
          }
        }
      }
    }
    ++count;
  }
  return count;
}

}  // namespace gridnav
