// The dynamics bundle of benches/dynamics_bundle.rs through Pinocchio's C++ library (the PyPI `pin`
// wheel's precompiled libpinocchio_default, with PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION).
// Built and run by benches/pinocchio/compare.py. Arguments: URDF path, then the base parameters:
// mount x y z roll pitch yaw, chassis mass, com x y z, inertia ixx iyy izz ixy ixz iyz, calls.
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <pinocchio/multibody.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include "moca_model.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace pin = pinocchio;

struct SplitMix {
  uint64_t s;
  double next() {
    s += 0x9E3779B97F4A7C15ull;
    uint64_t z = s;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return double(z >> 11) / double(1ull << 53);
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * next(); }
};

int main(int argc, char** argv) {
  if (argc < 18) {
    std::fprintf(stderr, "usage: bundle URDF mx my mz roll pitch yaw mass cx cy cz ixx iyy izz ixy ixz iyz [calls]\n");
    return 2;
  }
  double a[16];
  for (int i = 0; i < 16; ++i) a[i] = std::atof(argv[2 + i]);
  const long calls = argc > 18 ? std::atol(argv[18]) : 200000;

  const pin::Model model = moca_model(argv[1], a);
  pin::Data data(model);
  const auto ee = model.getFrameId("moca_ee");
  const int nv = model.nv;

  // The same state sequence as the Rust bench (joint order: base, then panda_joint1..7; every joint nq = 1).
  SplitMix rng{42};
  std::vector<Eigen::VectorXd> qs, vs, as;
  for (int k = 0; k < 1024; ++k) {
    Eigen::VectorXd q(nv), v(nv), acc(nv);
    for (int i = 0; i < nv; ++i) {
      const double lo = model.lowerPositionLimit[i], hi = model.upperPositionLimit[i];
      if (i < 2) q[i] = rng.uniform(-1.0, 1.0);
      else if (i == 2) q[i] = rng.uniform(-M_PI, M_PI);
      else q[i] = rng.uniform(lo, hi);
    }
    for (int i = 0; i < nv; ++i) v[i] = rng.uniform(-1.0, 1.0);
    for (int i = 0; i < nv; ++i) acc[i] = rng.uniform(-2.0, 2.0);
    qs.push_back(q); vs.push_back(v); as.push_back(acc);
  }
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(nv);
  pin::Data::Matrix6x J(6, nv);
  double checksum = 0.0;
  auto bundle = [&](int k) {
    J.setZero();
    pin::forwardKinematics(model, data, qs[k], vs[k], zero);
    pin::updateFramePlacement(model, data, ee);
    pin::computeFrameJacobian(model, data, qs[k], ee, pin::LOCAL_WORLD_ALIGNED, J);
    const auto drift = pin::getFrameClassicalAcceleration(model, data, ee, pin::LOCAL_WORLD_ALIGNED);
    pin::crba(model, data, qs[k]);
    pin::rnea(model, data, qs[k], vs[k], as[k]);
    return data.tau[0] + data.M(3, 3) + J(0, 3) + drift.linear()[0];
  };
  for (int i = 0; i < 20000; ++i) checksum += bundle(i % 1024);
  std::vector<double> times;
  times.reserve(calls);
  for (long i = 0; i < calls; ++i) {
    const auto t = std::chrono::steady_clock::now();
    const double c = bundle(int(i % 1024));
    const auto e = std::chrono::steady_clock::now();
    times.push_back(std::chrono::duration<double, std::nano>(e - t).count());
    checksum += c;
  }
  std::sort(times.begin(), times.end());
  std::printf("{\"impl\": \"pinocchio\", \"calls\": %ld, \"median_ns\": %.0f, \"p99_ns\": %.0f, \"checksum\": %.6e}\n",
              calls, times[times.size() / 2], times[times.size() * 99 / 100], checksum);
  return 0;
}
