// Position from the phases of several grid modules alone (no integrated accumulator, no prior).
//
// Module m maps a world displacement d (m, ENU) to the sheet displacement u_m = A_m d with
// A_m = (gamma_m R(beta_m)^-1)^-1, alpha_m R(beta_m) for the default gamma = 1/alpha; its bump
// phase says u_m only modulo the lattice L.  Given the phase changes delta_m = p_m - p0_m since
// the modules were anchored at a known position x0, the decoder finds the displacement d most
// consistent with all of them: the residuals r_m(d) = nearest_image(A_m d - delta_m) (sheet
// units, a fraction of each module's period) small for every m.  Search, coarse to fine: every
// lattice image of the coarsest module's phase inside the search square is a candidate; each is
// moved onto the nearest point consistent with the next coarser module, and so on to the finest,
// then refined by least squares over all modules, d += -(sum_m A_m^T r_m) / (sum_m alpha_m^2);
// the candidate with the smallest sum of squared residuals wins.  Two positions further apart
// than the unambiguous range cannot be told apart; inside it, a candidate whose largest residual
// is below the tolerance is the only one (the range is defined by that tolerance, see
// unambiguous_range), which lets a warm start skip the search (decode_near).  A search square
// larger than the range can hold a second consistent candidate: the decode is then ambiguous,
// and not confident.
// Fiete, Burak and Brookings (2008); Mathis, Herz and Stemmler (2012).  See docs/model.md.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace gridnav {

/// One module's geometry for the decoder.
struct ModuleGeometry {
  Eigen::Matrix2d sheet_from_world;  ///< A_m: sheet units per metre
  double alpha;                      ///< sheet units per metre (the spacing is 1 / alpha)
};

struct PhaseDecode {
  Eigen::Vector2d displacement = Eigen::Vector2d::Zero();  ///< d, m, from the anchor position
  Eigen::Vector2d position = Eigen::Vector2d::Zero();      ///< anchor + d, m ENU (ModuleSet fills it)
  double max_residual = 0.0;  ///< largest |r_m| at d, sheet units (0: perfectly consistent)
  double sum_squares = 0.0;   ///< sum_m |r_m|^2 at d
  double runner_up = 0.0;     ///< sum of squares of the best candidate elsewhere (inf: none)
  int candidates = 0;         ///< candidates evaluated (1: the warm start was enough)
  /// Global search only: another position, more than half the finest spacing away, is also
  /// consistent within the tolerance (the searched square is larger than the unambiguous range).
  bool ambiguous = false;
  bool confident = false;  ///< max_residual below the tolerance, and not ambiguous
};

class PhaseDecoder {
 public:
  /// modules: at least one; tolerance (sheet units, (0, 0.5)): the largest residual of a
  /// consistent decode; search_side (m, > 0): the side of the square around the anchor searched.
  PhaseDecoder(std::vector<ModuleGeometry> modules, double tolerance, double search_side);

  /// Global search (see the file comment).  deltas[m]: phase change of module m, sheet units.
  PhaseDecode decode(const std::vector<Eigen::Vector2d>& deltas) const;
  /// The same search in the square of side search_side centred on `center` (m, a displacement
  /// from the anchor) instead of the anchor.
  PhaseDecode decode_around(const std::vector<Eigen::Vector2d>& deltas, const Eigen::Vector2d& center) const;
  /// From a hint (m, a displacement from the anchor, e.g. the last decode plus the motion since):
  /// refined there first, and accepted without a search if it is consistent (largest residual
  /// below the tolerance; also beyond the searched square: the track continues where the code
  /// alone repeats); else decode_around(hint).
  PhaseDecode decode_near(const std::vector<Eigen::Vector2d>& deltas, const Eigen::Vector2d& hint) const;

  /// The largest residual (sheet units) of the modules at displacement d.
  double max_residual(const std::vector<Eigen::Vector2d>& deltas, const Eigen::Vector2d& d) const;
  /// Snaps d module by module, coarse to fine, then least squares (see the file comment).
  Eigen::Vector2d refine(const std::vector<Eigen::Vector2d>& deltas, Eigen::Vector2d d) const;

  /// Unambiguous range (m): the smallest Chebyshev distance max(|dx|, |dy|) of a displacement
  /// other than 0 (and further than half the finest spacing) at which every module's phase
  /// repeats within `tolerance`, searched up to search_limit (returns +inf if none is found).  A
  /// square area of this side can be decoded unambiguously.
  static double unambiguous_range(const std::vector<ModuleGeometry>& modules, double tolerance, double search_limit);
  /// The expected figure (m) for modules with independent, incommensurate lattices, comparable
  /// with unambiguous_range: half the side of the square that holds one accidental match on
  /// average (about the Chebyshev distance of the nearest one),
  /// 1/2 sqrt(pi (tol lambda_min)^2 / prod_m (2 pi tol^2 / sqrt 3)).
  static double theoretical_range(const std::vector<ModuleGeometry>& modules, double tolerance);

  const std::vector<ModuleGeometry>& modules() const { return modules_; }
  double tolerance() const { return tolerance_; }
  double search_side() const { return search_side_; }

 private:
  double sum_squares(const std::vector<Eigen::Vector2d>& deltas, const Eigen::Vector2d& d, double* max_r) const;
  std::vector<ModuleGeometry> modules_;  // coarsest first
  std::vector<int> order_;               // modules_[k] is the caller's module order_[k]
  std::vector<Eigen::Matrix2d> world_from_sheet_;
  double tolerance_, search_side_, alpha_sq_sum_ = 0.0;
};

}  // namespace gridnav
