#pragma once
/// @file The RMPF law (paper eq. 46): MPC, minus the perturbation estimate, minus the fuzzy
/// compensation, blended in and out by a weight so mode switches are bumpless.
#include <uvms/control/estimator.hpp>
#include <uvms/control/fuzzy.hpp>
#include <uvms/control/mpc.hpp>

namespace uvms::rmpf {

using control::Reference;
using control::Vec4;

struct CompensationConfig {
  control::NominalModel nominal;
  double prediction_time = 1.0;  ///< t_d [s]; sets K1, K2 (alpha of the estimator)
  estimator::Config estimator;
  fuzzy::CompensatorConfig fuzzy;
};

/// Output of the compensator for one step (all size 4, generalised coordinates).
struct Compensation {
  Vec4 delta_est = Vec4::Zero();  ///< perturbation estimate used this step [N, N, N m, N m]
  Vec4 rho = Vec4::Zero();        ///< fuzzy output (dimensionless)
  Vec4 u_fuzzy = Vec4::Zero();    ///< fuzzy compensation [N, N, N m, N m]
  Vec4 total = Vec4::Zero();      ///< delta_est + u_fuzzy: subtracted from tau_MPC at weight 1
};

/// Estimator + fuzzy compensator: what the compensator service runs.
class Compensator {
 public:
  explicit Compensator(const CompensationConfig& config);
  const CompensationConfig& config() const { return config_; }
  const estimator::PerturbationEstimator& estimator() const { return estimator_; }
  void reset();

  /// Outputs the compensation for step k (estimate before this step's update), then advances
  /// the estimator with this step's error. previous: what the plant did with step k-1's
  /// command; weight in [0, 1]: share applied by the loop; nominal: the nominal model's terms
  /// at x with M^ factorised (the MPC workspace's). Allocates nothing.
  void step(const plant::State& x, const Reference& r, const control::Actuation& previous,
            const plant::Workspace& nominal, double weight, double dt, Compensation& out);
  /// Same, evaluating the nominal model itself (for a process that runs no MPC law).
  void step(const plant::State& x, const Reference& r, const control::Actuation& previous,
            double weight, double dt, Compensation& out);

 private:
  CompensationConfig config_;
  plant::Model model_;
  plant::Workspace ws_;
  estimator::PerturbationEstimator estimator_;
  fuzzy::FuzzyCompensator fuzzy_;
};

/// tau = tau_MPC - weight * compensation.total. The single place where the two are
/// combined, so the in-process loop and the distributed services compute bitwise the same.
Vec4 combine(const Vec4& tau_mpc, const Compensation& compensation, double weight);

/// Weight ramp between modes: linear from `from` to `to` over `steps` steps starting at
/// `start_step`. steps == 0 switches at once.
struct BlendRamp {
  double from = 0.0;
  double to = 0.0;
  long start_step = 0;
  long steps = 0;
  double at(long step) const;
};

/// Output of one whole control step.
struct ControlOutput {
  Vec4 tau = Vec4::Zero();      ///< applied command [N, N, N m, N m]
  Vec4 tau_mpc = Vec4::Zero();  ///< nominal MPC part
  Compensation compensation;
  double weight = 0.0;
};

/// The whole control step in one object (in-process runs, benchmarks): MPC law +
/// compensator + combine. Allocates nothing per step.
class Controller {
 public:
  explicit Controller(const CompensationConfig& config);
  const mpc::MpcLaw& mpc() const { return mpc_; }
  const Compensator& compensator() const { return compensator_; }
  void reset();
  /// previous: what the plant did with the previous step's command.
  void step(const plant::State& x, const Reference& r, const control::Actuation& previous,
            double weight, double dt, ControlOutput& out);

 private:
  mpc::MpcLaw mpc_;
  mpc::Workspace mpc_ws_;
  Compensator compensator_;
};

}  // namespace uvms::rmpf
