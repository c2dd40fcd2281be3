// Work-precision of the heat solvers on a long-time problem, and the cost of
// assembly and KLU factorisation per particle at growing size. Not a test.
//
//   build/bench/heat_work_precision [--scaling-max N] > log   (writes bench/results/*.csv)
//
// Problem: 2D strip [0,1] x [0,H], Dirichlet T = 0 at x = 0 and 1 (antisymmetric
// mirrors), insulated mirrors at y = 0, H, alpha = 1,
//   T = sin(pi x) e^{-pi^2 t} + 0.5 sin(3 pi x) e^{-9 pi^2 t},
// integrated to t = 0.3: 1200 to 20000 times the explicit stability limit at
// the three resolutions. Error: max |T - T_exact| / max |T_exact(t_end)|.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "bench/bench_args.hpp"
#include "thermal/conduction_problem.hpp"
#include "thermal/solver/klu_timing.hpp"

using namespace thermosph;
using Clock = std::chrono::steady_clock;

namespace {

constexpr double pi = std::numbers::pi;

double exact(double x, double t) {
  return std::sin(pi * x) * std::exp(-pi * pi * t) + 0.5 * std::sin(3 * pi * x) * std::exp(-9 * pi * pi * t);
}

// nx x ny particles at spacing 1/nx, unit properties (alpha = 1), h = 1.3 dx;
// t receives T0(x) at each particle.
template <class T0>
void unit_lattice(int nx, int ny, ConductionProblem<2>& p, std::vector<double>& t, T0&& t0) {
  const double dx = 1.0 / nx;
  for (int iy = 0; iy < ny; ++iy)
    for (int ix = 0; ix < nx; ++ix) {
      p.position.emplace_back((ix + 0.5) * dx, (iy + 0.5) * dx);
      p.mass.push_back(dx * dx);
      p.density.push_back(1.0);
      p.smoothing_length.push_back(1.3 * dx);
      p.conductivity.push_back(1.0);
      p.specific_heat.push_back(1.0);
      t.push_back(t0((ix + 0.5) * dx));
    }
}

ConductionProblem<2> strip(int nx, int ny, std::vector<double>& t) {
  ConductionProblem<2> p;
  const double height = ny * (1.0 / nx);
  unit_lattice(nx, ny, p, t, [](double x) { return exact(x, 0.0); });
  auto wall = [](double at, int axis, double sign, bool insulated) {
    ThermalWall<2> w;
    w.point = Vec<2>::Zero();
    w.point[axis] = at;
    w.normal = Vec<2>::Zero();
    w.normal[axis] = sign;
    w.insulated = insulated;
    return w;
  };
  p.walls = {wall(0, 0, 1, false), wall(1, 0, -1, false), wall(0, 1, 1, true), wall(height, 1, -1, true)};
  p.setup(t);
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  long scaling_max = 1'000'000, klu_max = 100'000;
  bool skip_wp = false;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "--scaling-max")
        scaling_max = bench::integer_argument(a, bench::option_value(argc, argv, i), 0);
      else if (a == "--klu-max")
        klu_max = bench::integer_argument(a, bench::option_value(argc, argv, i), 0);
      else if (a == "--scaling-only")
        skip_wp = true;
      else
        throw bench::UsageError("unknown option " + a);
    }
  } catch (const bench::UsageError& e) {
    std::fprintf(stderr, "heat_work_precision: %s\nusage: %s [--klu-max N] [--scaling-max N] [--scaling-only]\n",
                 e.what(), argv[0]);
    return 2;
  }
  const std::string out_dir = std::string(THERMOSPH_SOURCE_DIR) + "/bench/results";
  std::filesystem::create_directories(out_dir);

  const double t_end = 0.3;
  std::ofstream wp(out_dir + "/heat_work_precision.csv", skip_wp ? std::ios::app : std::ios::trunc);
  if (!skip_wp)
    wp << "particles,nx,solver,tolerance_or_safety,wall_s,steps,rhs,jac,linear_setups,linear_iterations,"
          "rms_error_vs_exact,time_error_vs_reference,end_over_explicit_limit\n";
  for (int nx : {32, 64, 128, 256}) {
    if (skip_wp) break;
    const int ny = nx / 4;
    struct Run {
      HeatSolverKind kind;
      double tol;
      const char* name;
      bool jacobi = false;
    };
    std::vector<Run> runs;
    const bool big = nx == 256;
    for (double tol : {1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9})
      if (!big || tol == 1e-3 || tol == 1e-5 || tol == 1e-7)
        runs.push_back({HeatSolverKind::CvodeKlu, tol, "cvode_klu"});
    for (double tol : {1e-3, 1e-5, 1e-7})
      if (!big) runs.push_back({HeatSolverKind::CvodeSpgmr, tol, "cvode_spgmr"});
    for (double tol : {1e-3, 1e-5, 1e-7}) runs.push_back({HeatSolverKind::CvodePcg, tol, "cvode_pcg_jacobi", true});
    for (double safety : {0.9, 0.45, 0.225})
      if (!big || safety == 0.9) runs.push_back({HeatSolverKind::Explicit, safety, "explicit"});
    // Reference with the same spatial operator: KLU at rtol 1e-11 (isolates the
    // time-integration error of each run).
    std::vector<double> reference;
    {
      ConductionProblem<2> p = strip(nx, ny, reference);
      HeatSolverOptions o;
      o.relative_tolerance = 1e-11;
      o.absolute_tolerance = 1e-13;
      o.max_steps = 100'000'000;
      auto integ = make_heat_integrator(p, o, 0.0, reference.data());
      integ->advance_to(t_end, reference.data());
    }
    for (const Run& r : runs) {
      std::vector<double> t;
      ConductionProblem<2> p = strip(nx, ny, t);
      const double limit = 2.0 / p.op().spectral_bound();
      HeatSolverOptions o;
      o.kind = r.kind;
      o.relative_tolerance = r.kind == HeatSolverKind::Explicit ? 1e-6 : r.tol;
      o.absolute_tolerance = r.kind == HeatSolverKind::Explicit ? 1e-8 : 1e-2 * r.tol;
      if (r.kind == HeatSolverKind::Explicit) o.explicit_safety = r.tol;
      o.preconditioner = r.jacobi ? HeatPreconditioner::Jacobi : HeatPreconditioner::None;
      o.max_steps = 100'000'000;
      const auto t0 = Clock::now();
      auto integ = make_heat_integrator(p, o, 0.0, t.data());
      integ->advance_to(t_end, t.data());
      const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
      double e2 = 0.0, a2 = 0.0, d2 = 0.0;
      for (int j = 0; j < p.size(); ++j) {
        const double ex = exact(p.position[j][0], t_end);
        e2 += (t[j] - ex) * (t[j] - ex);
        a2 += ex * ex;
        d2 += (t[j] - reference[j]) * (t[j] - reference[j]);
      }
      const double rms = std::sqrt(e2 / a2), time_err = std::sqrt(d2 / a2);
      const HeatSolverStats s = integ->stats();
      wp << p.size() << ',' << nx << ',' << r.name << ',' << r.tol << ',' << wall << ',' << s.steps << ','
         << s.rhs_evaluations << ',' << s.jacobian_evaluations << ',' << s.linear_setups << ',' << s.linear_iterations
         << ',' << rms << ',' << time_err << ',' << t_end / limit << '\n';
      std::printf(
          "N=%5d %-12s %s=%7.1e  %8.4f s  steps=%7ld  rms error vs exact %.3e  time error vs reference %.3e"
          "  (end = %.0f x explicit limit)\n",
          p.size(), r.name, r.kind == HeatSolverKind::Explicit ? "safety" : "tol", r.tol, wall, s.steps, rms, time_err,
          t_end / limit);
      std::fflush(stdout);
    }
  }
  wp.close();

  // Assembly and factorisation cost per particle (square 2D lattices).
  std::ofstream sc(out_dir + "/heat_scaling.csv");
  sc << "particles,nonzeros,neighbour_build_s,kernel_s,assembly_s,klu_first_setup_s,klu_refactor_s,klu_solve_s,"
        "pcg_jacobi_solve_s,pcg_iterations\n";
  for (long n : {10'000L, 100'000L, 1'000'000L}) {
    if (n > scaling_max) break;
    const int side = static_cast<int>(std::lround(std::sqrt(static_cast<double>(n))));
    ConductionProblem<2> p;
    const double dx = 1.0 / side;
    std::vector<double> t;
    unit_lattice(side, side, p, t, [](double) { return 300.0; });
    // Time the pieces of setup separately.
    NeighbourList list;
    PairKernel<2> kernel;
    auto t0 = Clock::now();
    build_neighbour_list<2>(p.position, side * side, 2.6 * dx, list);
    const double t_list = std::chrono::duration<double>(Clock::now() - t0).count();
    t0 = Clock::now();
    evaluate_pair_kernel<2>(KernelKind::CubicSpline, p.position, p.smoothing_length, list, kernel);
    const double t_kernel = std::chrono::duration<double>(Clock::now() - t0).count();
    ConductionOperator<2> op(ConductivityMean::Harmonic, 0.1);
    typename ConductionOperator<2>::Inputs in;
    in.position = &p.position;
    in.mass = &p.mass;
    in.density = &p.density;
    in.smoothing_length = &p.smoothing_length;
    in.conductivity = &p.conductivity;
    in.specific_heat = &p.specific_heat;
    op.assemble(list, kernel, in);  // first call builds the pattern too
    t0 = Clock::now();
    op.assemble(list, kernel, in);  // values only
    const double t_assembly = std::chrono::duration<double>(Clock::now() - t0).count();
    const double gamma = 1e3 * dx * dx;  // a BDF step far beyond the explicit limit
    KluTiming k{-1, -1, -1};             // -1: not measured (KLU fill grows too fast, see README)
    if (side * side <= klu_max) k = time_klu(op.matrix(), gamma);
    const KrylovTiming pcg = time_jacobi_pcg(op.matrix(), gamma, 1e-8);
    sc << side * side << ',' << op.matrix().nonZeros() << ',' << t_list << ',' << t_kernel << ',' << t_assembly << ','
       << k.first_setup_s << ',' << k.refactor_s << ',' << k.solve_s << ',' << pcg.solve_s << ',' << pcg.iterations
       << '\n';
    sc.flush();
    std::printf("N=%8d Jacobi-PCG solve %.4f s, %d iterations (%.1f ns per particle and iteration)\n", side * side,
                pcg.solve_s, pcg.iterations, 1e9 * pcg.solve_s / (side * side) / std::max(1, pcg.iterations));
    std::printf(
        "N=%8d nnz=%9ld  list %.3f s  kernel %.3f s  assembly %.3f s  KLU first %.3f s  refactor %.3f s  solve %.3f s"
        "  | per particle: assembly %.1f ns, KLU refactor %.2f us\n",
        side * side, static_cast<long>(op.matrix().nonZeros()), t_list, t_kernel, t_assembly, k.first_setup_s,
        k.refactor_s, k.solve_s, 1e9 * t_assembly / (side * side), 1e6 * k.refactor_s / (side * side));
    std::fflush(stdout);
  }
  return 0;
}
