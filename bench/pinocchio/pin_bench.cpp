// Times Pinocchio's RNEA, ABA and CRBA on a URDF arm over a CSV of states (q, v, a / tau),
// the same protocol as neuromotor's `time_dynamics` example: per call, minimum over repetitions.
// Also prints Pinocchio's results on the first state, for the cross-check.
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  if (argc < 4) {
    std::cerr << "usage: pin_bench ARM.urdf STATES.csv REPS\n";
    return 2;
  }
  pinocchio::Model model;
  pinocchio::urdf::buildModel(argv[1], model);
  pinocchio::Data data(model);
  const int n = model.nv;
  std::ifstream in(argv[2]);
  std::string line;
  std::getline(in, line);  // header
  std::vector<Eigen::VectorXd> q, v, a;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    std::vector<double> row;
    while (std::getline(ss, cell, ',')) row.push_back(std::stod(cell));
    if ((int)row.size() != 3 * n) {
      std::cerr << "bad row\n";
      return 1;
    }
    q.push_back(Eigen::Map<Eigen::VectorXd>(row.data(), n));
    v.push_back(Eigen::Map<Eigen::VectorXd>(row.data() + n, n));
    a.push_back(Eigen::Map<Eigen::VectorXd>(row.data() + 2 * n, n));
  }
  const int reps = std::stoi(argv[3]);
  const size_t m = q.size();
  double sink = 0.0;
  auto time = [&](auto&& f) {
    double best = std::numeric_limits<double>::infinity();
    for (int r = 0; r < reps; ++r) {
      auto t0 = std::chrono::steady_clock::now();
      for (size_t s = 0; s < m; ++s) sink += f(s);
      auto t1 = std::chrono::steady_clock::now();
      best = std::min(best, std::chrono::duration<double, std::nano>(t1 - t0).count() / m);
    }
    return best;
  };
  double t_rnea = time([&](size_t s) { return pinocchio::rnea(model, data, q[s], v[s], a[s])[0]; });
  double t_aba = time([&](size_t s) { return pinocchio::aba(model, data, q[s], v[s], a[s])[0]; });
  double t_crba = time([&](size_t s) { return pinocchio::crba(model, data, q[s])(0, n - 1); });
  std::printf("{\"lib\":\"pinocchio\",\"dof\":%d,\"states\":%zu,\"rnea_ns\":%.2f,\"aba_ns\":%.2f,\"crba_ns\":%.2f,\"sink\":%g}\n", n, m, t_rnea,
              t_aba, t_crba, sink);
  Eigen::VectorXd tau = pinocchio::rnea(model, data, q[0], v[0], a[0]);
  Eigen::VectorXd qdd = pinocchio::aba(model, data, q[0], v[0], a[0]);
  Eigen::MatrixXd M = pinocchio::crba(model, data, q[0]);
  M.triangularView<Eigen::StrictlyLower>() = M.transpose().triangularView<Eigen::StrictlyLower>();
  std::printf("{\"check\":\"pinocchio\",\"rnea\":[");
  for (int i = 0; i < n; ++i) std::printf("%s%.17g", i ? "," : "", tau[i]);
  std::printf("],\"aba\":[");
  for (int i = 0; i < n; ++i) std::printf("%s%.17g", i ? "," : "", qdd[i]);
  std::printf("],\"mass\":[");
  for (int i = 0; i < n * n; ++i) std::printf("%s%.17g", i ? "," : "", M(i / n, i % n));
  std::printf("]}\n");
  return 0;
}
