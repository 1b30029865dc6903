// Times Pinocchio's C++ rnea in the same tight loop as exported_inverse_dynamics.c.
//
// Built by benchmarks/inverse_dynamics_c.py against the headers and libraries of the pip
// "pin" wheel (its cmeel.prefix). The model is the one Python's Pinocchio builds from our
// exported URDF, gravity set, saved with Model.saveToBinary: the very same model as
// scara_ocp.engines uses, with no URDF parser needed here.
// Usage: pinocchio_rnea MODEL STATES COUNT PASSES REPEATS TAU_OUT
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <vector>

#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/serialization.hpp>

int main(int argc, char **argv) {
  if (argc != 7) {
    std::fprintf(stderr, "usage: %s MODEL STATES COUNT PASSES REPEATS TAU_OUT\n", argv[0]);
    return 2;
  }
  pinocchio::Model model;
  model.loadFromBinary(argv[1]);
  pinocchio::Data data(model);
  const long count = std::atol(argv[3]), passes = std::atol(argv[4]),
             repeats = std::atol(argv[5]);
  const int n = model.nv;
  std::vector<double> raw(3 * n * count);
  std::ifstream in(argv[2], std::ios::binary);
  if (!in.read(reinterpret_cast<char *>(raw.data()), raw.size() * sizeof(double))) {
    std::fprintf(stderr, "%s: cannot read %ld states from %s\n", argv[0], count, argv[2]);
    return 1;
  }
  // Each state as three Eigen vectors, so that rnea is called on plain VectorXd.
  std::vector<Eigen::VectorXd> q(count), v(count), a(count);
  for (long k = 0; k < count; ++k) {
    q[k] = Eigen::Map<const Eigen::VectorXd>(raw.data() + 3 * n * k, n);
    v[k] = Eigen::Map<const Eigen::VectorXd>(raw.data() + 3 * n * k + n, n);
    a[k] = Eigen::Map<const Eigen::VectorXd>(raw.data() + 3 * n * k + 2 * n, n);
  }
  std::vector<double> times(repeats);
  double checksum = 0.0;
  for (long r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    for (long p = 0; p < passes; ++p) {
      for (long k = 0; k < count; ++k) {
        checksum += pinocchio::rnea(model, data, q[k], v[k], a[k]).sum();
      }
    }
    const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
    times[r] = elapsed.count() / double(passes * count);
  }
  std::vector<double> taus(n * count);
  for (long k = 0; k < count; ++k) {
    Eigen::Map<Eigen::VectorXd>(taus.data() + n * k, n) = pinocchio::rnea(model, data, q[k], v[k], a[k]);
  }
  std::ofstream out(argv[6], std::ios::binary);
  out.write(reinterpret_cast<const char *>(taus.data()), taus.size() * sizeof(double));
  std::sort(times.begin(), times.end());
  std::printf("best_ns %.3f median_ns %.3f checksum %.17g\n", 1e9 * times[0],
              1e9 * times[repeats / 2], checksum);
  return 0;
}
