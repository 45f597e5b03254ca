#pragma once
// Benchmark-only code (never part of a library): the 3-PRS calibration of the seed, written as
// one tight loop per limb and stage with fixed-size Eigen types, no parameter blocks, no
// problem objects, no stored Jacobian. It is the arithmetic floor pkmcal's generic machinery
// is measured against (docs/benchmarks.md, "Against the fused floor"), and a second method for
// pkmcal's results: the same residuals (the seed's Eqs. 8 and 13, and the refinement's
// point-on-plane and point-on-sliding-sphere), the same Gauss-Newton steps (normal equations
// solved by LDLT, QR when not positive definite, on the same manifolds: a unit normal moved in
// its tangent plane and normalised, an angle wrapped, a point and a direction moved within the
// limb plane) and the same stopping rule and line search (optimizer.cpp), so it reaches the
// same parameters to round-off. It takes pkmcal's tangent basis of a unit vector and its
// limb-plane frame, and sums each Jacobian entry in the same order: the stopping rule's
// relative RMS change (1e-12) is decided near the residuals' own round-off (a residual of
// 1e-5 m from lengths of 0.5 m keeps ~11 digits), and two codes that round differently can
// stop one update apart (1e-13 in the parameters).

#include <array>

#include "pkmcal/framework/measurement.h"
#include "pkmcal/mechanisms/prs3/prs3_geometry.h"

namespace pkmcal::floor {

struct FusedResult {
  prs3::Prs3Geometry geometry;
  int iterations = 0;            ///< Gauss-Newton updates over every limb and stage
  std::array<int, 9> updates{};  ///< of each stage (0-2) and limb (0-2): [3 * stage + limb]
  bool converged = true;
};

/// The two steps (`calibrate --seed-only`, Gauss-Newton) from `start` on `data`'s rows;
/// `refine` adds the joint refinement of each limb's ten parameters (the default plan).
FusedResult FusedCalibration(const prs3::Prs3Geometry& start, const MeasurementSet& data,
                             bool refine);

}  // namespace pkmcal::floor
