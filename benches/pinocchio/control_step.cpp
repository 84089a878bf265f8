// The C++ reference of one control step (benches/control_step.rs): Pinocchio's dynamics (FK with
// velocities, frame Jacobian, classical acceleration, CRBA, nonlinear effects, gravity), the weighted
// inverse in fixed-size Eigen, and a proxsuite dense warm-started solve of the same QP as ours, exported
// per tick by `cargo bench --bench control_step -- --dump FILE` (second-order cones as polytopes:
// proxsuite solves QPs). Built and run by benches/pinocchio/compare_control.py.
// Arguments: URDF, the 16 base numbers of moca_model.hpp, the dump file, rounds.
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <proxsuite/proxqp/dense/dense.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "moca_model.hpp"

namespace pin = pinocchio;
using namespace proxsuite::proxqp;

struct Tick {
  Eigen::VectorXd q, qd, g, b, u, l, x_ours;
  bool cone_active = false;
  Eigen::MatrixXd H, A, C;
};

static std::vector<double> numbers(std::istringstream& in) {
  std::vector<double> v;
  double x;
  while (in >> x) v.push_back(x);
  return v;
}

int main(int argc, char** argv) {
  if (argc < 20) {
    std::fprintf(stderr, "usage: control_step URDF <16 base numbers> DUMP ROUNDS\n");
    return 2;
  }
  double a[16];
  for (int i = 0; i < 16; ++i) a[i] = std::atof(argv[2 + i]);
  const pin::Model model = moca_model(argv[1], a);
  const int rounds = std::atoi(argv[19]);
  pin::Data data(model);
  const auto ee = model.getFrameId("moca_ee");
  const int nv = model.nv, n = 30;
  std::ifstream file(argv[18]);
  std::vector<Tick> ticks;
  std::string line;
  while (std::getline(file, line)) {
    std::istringstream in(line);
    std::string tag;
    in >> tag;
    if (tag == "tick") {
      auto v = numbers(in);
      Tick t;
      t.q = Eigen::Map<Eigen::VectorXd>(v.data(), nv);
      t.qd = Eigen::Map<Eigen::VectorXd>(v.data() + nv, nv);
      ticks.push_back(t);
    } else if (tag == "H") {
      auto v = numbers(in);
      ticks.back().H = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(v.data(), n, n);
    } else if (tag == "g") {
      auto v = numbers(in);
      ticks.back().g = Eigen::Map<Eigen::VectorXd>(v.data(), n);
    } else if (tag == "A") {
      auto v = numbers(in);
      ticks.back().A = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(v.data(), 6, n);
    } else if (tag == "b") {
      auto v = numbers(in);
      ticks.back().b = Eigen::Map<Eigen::VectorXd>(v.data(), 6);
    } else if (tag == "C") {
      int rows;
      in >> rows;
      auto v = numbers(in);
      ticks.back().C = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(v.data(), rows, n);
    } else if (tag == "x") {
      int cone;
      in >> cone;
      auto v = numbers(in);
      ticks.back().cone_active = cone != 0;
      ticks.back().x_ours = Eigen::Map<Eigen::VectorXd>(v.data(), v.size());
    } else if (tag == "u") {
      auto v = numbers(in);
      ticks.back().u = Eigen::Map<Eigen::VectorXd>(v.data(), v.size());
      ticks.back().l = Eigen::VectorXd::Constant(v.size(), -1e20);
    }
  }
  if (ticks.empty()) {
    std::fprintf(stderr, "no ticks in %s\n", argv[18]);
    return 2;
  }
  const int n_in = int(ticks[0].C.rows());
  dense::QP<double> qp(n, 6, n_in);
  qp.settings.eps_abs = 1e-8;
  qp.settings.verbose = false;
  qp.settings.initial_guess = InitialGuessStatus::WARM_START_WITH_PREVIOUS_RESULT;
  pin::Data::Matrix6x J(6, nv);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(nv);
  std::vector<double> times;
  double checksum = 0.0;
  long iterations = 0, failures = 0, compared = 0;
  double max_diff = 0.0;
  std::vector<double> diffs;
  for (int r = 0; r < rounds; ++r) {
    bool first = true;
    for (const Tick& t : ticks) {
      const auto t0 = std::chrono::steady_clock::now();
      // Dynamics.
      J.setZero();
      pin::forwardKinematics(model, data, t.q, t.qd, zero);
      pin::updateFramePlacement(model, data, ee);
      pin::computeFrameJacobian(model, data, t.q, ee, pin::LOCAL_WORLD_ALIGNED, J);
      const auto drift = pin::getFrameClassicalAcceleration(model, data, ee, pin::LOCAL_WORLD_ALIGNED);
      pin::crba(model, data, t.q);
      pin::nonLinearEffects(model, data, t.q, t.qd);
      pin::computeGeneralizedGravity(model, data, t.q);
      // The weighted inverse (MOCA's block-diagonal M with M_adm; W as in arm priority).
      Eigen::Matrix<double, 10, 10> M = Eigen::Matrix<double, 10, 10>::Zero();
      M.diagonal().head<3>() << 20.0, 20.0, 5.0;
      M.bottomRightCorner<7, 7>() = data.M.bottomRightCorner<7, 7>().selfadjointView<Eigen::Upper>();
      Eigen::Matrix<double, 10, 1> w;
      w << 20, 20, 20, 1, 1, 1, 1, 1, 1, 1;
      const Eigen::Matrix<double, 6, 10> Jf = J;
      const Eigen::Matrix<double, 10, 10> Minv = M.llt().solve(Eigen::Matrix<double, 10, 10>::Identity());
      const Eigen::Matrix<double, 10, 1> s = w.cwiseSqrt().cwiseInverse();
      const Eigen::Matrix<double, 10, 10> Ainv = s.asDiagonal() * Minv * s.asDiagonal();
      const Eigen::Matrix<double, 6, 6> Linv = Jf * Minv * Jf.transpose();
      const Eigen::Matrix<double, 6, 6> L = Linv.llt().solve(Eigen::Matrix<double, 6, 6>::Identity());
      const Eigen::Matrix<double, 6, 6> LW =
          (Jf * Ainv * Jf.transpose()).llt().solve(Eigen::Matrix<double, 6, 6>::Identity());
      const Eigen::Matrix<double, 10, 6> Jbar = Ainv * Jf.transpose() * LW;
      // The QP (the same data as ours this tick), warm-started.
      if (first) {
        qp.init(t.H, t.g, t.A, t.b, t.C, t.l, t.u);
        first = false;
      } else {
        qp.update(t.H, t.g, t.A, t.b, t.C, t.l, t.u);
      }
      qp.solve();
      times.push_back(std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count());
      iterations += qp.results.info.iter;
      if (qp.results.info.status != QPSolverOutput::PROXQP_SOLVED) {
        ++failures;
      } else if (r == 0 && !t.cone_active && t.x_ours.size() >= 10) {
        // The cross-check: where no cone binds, both solvers solve the same QP; compare the
        // accelerations x, relative to their size.
        const double scale = std::max(1.0, t.x_ours.head(10).cwiseAbs().maxCoeff());
        const double d = (qp.results.x.head(10) - t.x_ours.head(10)).cwiseAbs().maxCoeff() / scale;
        max_diff = std::max(max_diff, d);
        diffs.push_back(d);
        ++compared;
      }
      checksum += qp.results.x[3] + Jbar(3, 0) + L(0, 0) + drift.linear()[0] + data.g[3];
    }
  }
  std::sort(times.begin(), times.end());
  std::sort(diffs.begin(), diffs.end());
  const double diff_median = diffs.empty() ? 0.0 : diffs[diffs.size() / 2];
  const double diff_p99 = diffs.empty() ? 0.0 : diffs[diffs.size() * 99 / 100];
  const long over = long(diffs.end() - std::upper_bound(diffs.begin(), diffs.end(), 1e-6));
  std::printf("{\"impl\": \"pinocchio+proxsuite\", \"ticks\": %zu, \"median_ns\": %.0f, \"p99_9_ns\": %.0f, "
              "\"iterations_per_solve\": %.2f, \"failures\": %ld, \"compared\": %ld, \"max_rel_diff_x\": %.3e, \"median_rel_diff_x\": %.3e, "
              "\"p99_rel_diff_x\": %.3e, \"over_1e-6\": %ld, "
              "\"checksum\": %.6e}\n",
              times.size(), times[times.size() / 2], times[std::min(times.size() - 1, times.size() * 999 / 1000)],
              double(iterations) / double(times.size()), failures, compared, max_diff, diff_median, diff_p99, over, checksum);
  return 0;
}
