#include "pkmcal/framework/robust_loss.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>

#include "pkmcal/framework/error.h"

namespace pkmcal {
namespace {

class HuberLoss final : public RobustLoss {
 public:
  explicit HuberLoss(double a) : RobustLoss(a), b_(a * a) {}
  std::string Name() const override { return "huber"; }
  void Evaluate(double s, double rho[3]) const override {
    if (s > b_) {
      const double r = std::sqrt(s);
      rho[0] = 2.0 * scale() * r - b_;
      rho[1] = scale() / r;
      rho[2] = -0.5 * rho[1] / s;
    } else {
      rho[0] = s;
      rho[1] = 1.0;
      rho[2] = 0.0;
    }
  }

 private:
  double b_;
};

class SoftL1Loss final : public RobustLoss {
 public:
  explicit SoftL1Loss(double a) : RobustLoss(a), b_(a * a) {}
  std::string Name() const override { return "soft_l1"; }
  void Evaluate(double s, double rho[3]) const override {
    const double sum = 1.0 + s / b_;
    const double root = std::sqrt(sum);
    rho[0] = 2.0 * b_ * (root - 1.0);
    rho[1] = 1.0 / root;
    rho[2] = -0.5 / b_ * rho[1] / sum;
  }

 private:
  double b_;
};

class CauchyLoss final : public RobustLoss {
 public:
  explicit CauchyLoss(double a) : RobustLoss(a), b_(a * a) {}
  std::string Name() const override { return "cauchy"; }
  void Evaluate(double s, double rho[3]) const override {
    const double sum = 1.0 + s / b_;
    const double inverse = 1.0 / sum;
    rho[0] = b_ * std::log1p(s / b_);
    rho[1] = inverse;
    rho[2] = -inverse * inverse / b_;
  }

 private:
  double b_;
};

class TukeyLoss final : public RobustLoss {
 public:
  explicit TukeyLoss(double a) : RobustLoss(a), b_(a * a) {}
  std::string Name() const override { return "tukey"; }
  void Evaluate(double s, double rho[3]) const override {
    if (s <= b_) {
      const double v = 1.0 - s / b_;
      rho[0] = b_ / 3.0 * (1.0 - v * v * v);
      rho[1] = v * v;
      rho[2] = -2.0 * v / b_;
    } else {
      rho[0] = b_ / 3.0;
      rho[1] = 0.0;
      rho[2] = 0.0;
    }
  }

 private:
  double b_;
};

}  // namespace

double RobustLoss::Rho(double s) const {
  double rho[3];
  Evaluate(s, rho);
  return rho[0];
}

double RobustLoss::Weight(double s) const {
  double rho[3];
  Evaluate(s, rho);
  return rho[1];
}

std::vector<std::string> RobustLossNames() { return {"huber", "soft_l1", "cauchy", "tukey"}; }

std::shared_ptr<const RobustLoss> MakeRobustLoss(const std::string& name, double scale) {
  const std::vector<std::string> names = RobustLossNames();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    throw UsageError(fmt::format("unknown loss '{}' (valid: {})", name, fmt::join(names, ", ")));
  }
  if (!std::isfinite(scale) || scale <= 0.0) {
    throw UsageError(fmt::format("loss scale {} must be finite and > 0 (metres)", scale));
  }
  if (name == "huber") return std::make_shared<HuberLoss>(scale);
  if (name == "soft_l1") return std::make_shared<SoftL1Loss>(scale);
  if (name == "cauchy") return std::make_shared<CauchyLoss>(scale);
  return std::make_shared<TukeyLoss>(scale);
}

}  // namespace pkmcal
