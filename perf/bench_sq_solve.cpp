// One superquadric-superquadric solve, measured alone (docs/performance.md, "The warm solve"): the
// pairs of bench_tradeoff (the thesis's prolate 2:1 and oblate 6:1.5:6 shapes at 0.1-3% overlap,
// warm-started from one step earlier) at blockiness n, solved warm and cold with a chosen set of
// the solver's shortcuts (kernels/geometry/superquadric_contact.hpp, detail::SqShortcuts).
//
//   bench_sq_solve [--n N] [--float] [--pairs P] [--shortcuts LEPR] [--passes K]
//     --shortcuts: four 0/1 flags, lazy_hessian, ellipsoid_closed_form, predicted_surface_stop,
//                  reuse_midway_gauge (default 1111)
//     --passes K:  time the solves, best of K passes (default 0: accuracy only)
//
// Accuracy: overlap, normal, contact point, curvature radius and Hertz force (sqrt(R*) delta^1.5)
// against a cold solve at tolerance 1e-12 without shortcuts. Instruction counts, repeatable on a
// shared machine: valgrind --tool=callgrind --instr-atstart=no --collect-atstart=no bench_sq_solve
// --count ... dumps the warm solves (part 1) and the cold ones (part 2); divide by --pairs.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#else
#define CALLGRIND_START_INSTRUMENTATION
#define CALLGRIND_STOP_INSTRUMENTATION
#define CALLGRIND_TOGGLE_COLLECT
#define CALLGRIND_DUMP_STATS_AT(x)
#endif

#include "kernels/geometry/superquadric_contact.hpp"

namespace {
using namespace tumbler;
using D = double;

struct PairCase {
  SuperquadricShape<D> a, b;
  Quat<D> qa, qb, qb_prev;
  Vec3<D> xb, xb_prev;
};

const detail::SqShortcuts kNone{false, false, false, false};

std::vector<PairCase> make_pairs(int count, double n) {
  const SuperquadricShape<D> prolate{1.2e-3, 2.4e-3, 1.2e-3, n, n}, oblate{3e-3, 0.75e-3, 3e-3, n, n};
  std::mt19937 g(7);
  std::uniform_real_distribution<D> u(-1, 1), w(0, 1);
  auto random_quat = [&] { return quat_axis_angle(Vec3<D>{u(g), u(g), u(g)}, M_PI * w(g)); };
  SqContactOptions<D> ref;
  ref.tolerance = 1e-12;
  ref.max_iterations = 100;
  std::vector<PairCase> out;
  while (int(out.size()) < count) {
    PairCase c;
    c.a = w(g) < 0.5 ? prolate : oblate;
    c.b = w(g) < 0.5 ? prolate : oblate;
    c.qa = random_quat();
    c.qb = random_quat();
    const Vec3<D> dir = normalized(Vec3<D>{u(g), u(g), u(g)});
    const D smallest = std::min({c.a.a, c.a.b, c.a.c, c.b.a, c.b.b, c.b.c});
    const D target = (0.001 + 0.03 * w(g)) * smallest;
    D lo = 0, hi = 1e-2;
    for (int k = 0; k < 80; ++k) {
      const D mid = 0.5 * (lo + hi);
      const auto r = detail::superquadric_contact_with(kNone, c.a, Vec3<D>{}, c.qa, c.b, mid * dir, c.qb, ref, {});
      if (r.contact && r.overlap > target) lo = mid; else hi = mid;
    }
    c.xb = lo * dir;
    c.xb_prev = c.xb - 5e-6 * normalized(Vec3<D>{u(g), u(g), u(g)});  // 1e-5 s at 0.5 m/s
    c.qb_prev = quat_axis_angle(Vec3<D>{u(g), u(g), u(g)}, 2e-4) * c.qb;  // and at 20 rad/s
    out.push_back(c);
  }
  return out;
}

template <class R>
SqContactResult<R> solve(const detail::SqShortcuts& sc, const PairCase& c, bool previous, const SqWarmStart<R>& w) {
  auto shape = [](const SuperquadricShape<D>& s) { return SuperquadricShape<R>{R(s.a), R(s.b), R(s.c), R(s.n1), R(s.n2)}; };
  auto quat = [](const Quat<D>& q) { return Quat<R>{R(q.w), R(q.x), R(q.y), R(q.z)}; };
  const Vec3<D> xb = previous ? c.xb_prev : c.xb;
  return detail::superquadric_contact_with(sc, shape(c.a), Vec3<R>{}, quat(c.qa), shape(c.b), Vec3<R>{R(xb.x), R(xb.y), R(xb.z)},
                                           quat(previous ? c.qb_prev : c.qb), SqContactOptions<R>{}, w);
}

Vec3<D> widen(const Vec3<float>& v) { return {v.x, v.y, v.z}; }
Vec3<D> widen(const Vec3<D>& v) { return v; }

template <class R>
int run(const std::vector<PairCase>& pairs, const detail::SqShortcuts& sc, int passes, bool count, const char* label) {
  std::vector<SqWarmStart<R>> warm;
  for (const auto& c : pairs) warm.push_back(solve<R>(sc, c, true, SqWarmStart<R>{}).warm);
  std::vector<SqContactResult<R>> wr(pairs.size()), cr(pairs.size());
  if (count) {
    CALLGRIND_START_INSTRUMENTATION;
    CALLGRIND_TOGGLE_COLLECT;
    for (std::size_t k = 0; k < pairs.size(); ++k) wr[k] = solve<R>(sc, pairs[k], false, warm[k]);
    CALLGRIND_TOGGLE_COLLECT;
    CALLGRIND_DUMP_STATS_AT("warm");
    CALLGRIND_TOGGLE_COLLECT;
    for (std::size_t k = 0; k < pairs.size(); ++k) cr[k] = solve<R>(sc, pairs[k], false, SqWarmStart<R>{});
    CALLGRIND_TOGGLE_COLLECT;
    CALLGRIND_DUMP_STATS_AT("cold");
    CALLGRIND_STOP_INSTRUMENTATION;
    return 0;
  }
  double best_warm = INFINITY, best_cold = INFINITY;
  for (int p = 0; p < std::max(passes, 1); ++p) {
    const auto t0 = std::chrono::steady_clock::now();
    for (std::size_t k = 0; k < pairs.size(); ++k) wr[k] = solve<R>(sc, pairs[k], false, warm[k]);
    const auto t1 = std::chrono::steady_clock::now();
    for (std::size_t k = 0; k < pairs.size(); ++k) cr[k] = solve<R>(sc, pairs[k], false, SqWarmStart<R>{});
    const auto t2 = std::chrono::steady_clock::now();
    best_warm = std::min(best_warm, std::chrono::duration<double>(t1 - t0).count());
    best_cold = std::min(best_cold, std::chrono::duration<double>(t2 - t1).count());
  }
  SqContactOptions<D> ref_opt;
  ref_opt.tolerance = 1e-12;
  ref_opt.max_iterations = 100;
  for (int cold = 0; cold < 2; ++cold) {
    std::vector<double> e_ov, e_n, e_p, e_r, e_f;
    double iterations = 0;
    int fallbacks = 0, not_converged = 0;
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      const auto& c = pairs[k];
      const auto ref = detail::superquadric_contact_with(kNone, c.a, Vec3<D>{}, c.qa, c.b, c.xb, c.qb, ref_opt, {});
      const auto& r = cold ? cr[k] : wr[k];
      const D smallest = std::min({c.a.a, c.a.b, c.a.c, c.b.a, c.b.b, c.b.c});
      const Vec3<D> n = widen(r.normal);
      e_ov.push_back(std::fabs(D(r.overlap) - ref.overlap) / smallest);
      e_n.push_back(std::atan2(norm(cross(n, ref.normal)), dot(n, ref.normal)));
      e_p.push_back(norm(widen(r.point) - ref.point) / smallest);
      e_r.push_back(std::max(std::fabs(D(r.radius_a) / ref.radius_a - 1), std::fabs(D(r.radius_b) / ref.radius_b - 1)));
      const D r_ref = ref.radius_a * ref.radius_b / (ref.radius_a + ref.radius_b);
      const D r_got = D(r.radius_a) * D(r.radius_b) / (D(r.radius_a) + D(r.radius_b));
      const D f_ref = std::sqrt(r_ref) * std::pow(ref.overlap, 1.5);
      const D f = r.contact && r.converged ? std::sqrt(r_got) * std::pow(std::max(D(r.overlap), 0.0), 1.5) : 0.0;
      e_f.push_back(std::fabs(f / f_ref - 1));
      iterations += r.iterations;
      fallbacks += r.fallback;
      not_converged += !r.converged;
    }
    auto median = [](std::vector<double> v) { std::sort(v.begin(), v.end()); return v[v.size() / 2]; };
    auto maxof = [](const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); };
    std::printf("{\"n\": %g, \"precision\": \"%s\", \"shortcuts\": \"%s\", \"start\": \"%s\", \"ns_per_solve\": %.0f, "
                "\"iterations_mean\": %.2f, \"fallbacks\": %d, \"not_converged\": %d, "
                "\"overlap_error\": [%.2e, %.2e], \"normal_error\": [%.2e, %.2e], \"point_error\": [%.2e, %.2e], "
                "\"radius_error\": [%.2e, %.2e], \"force_error\": [%.2e, %.2e]}\n",
                pairs[0].a.n1, sizeof(R) == 8 ? "double" : "float", label, cold ? "cold" : "warm",
                passes > 0 ? 1e9 * (cold ? best_cold : best_warm) / pairs.size() : 0.0, iterations / pairs.size(), fallbacks,
                not_converged, median(e_ov), maxof(e_ov), median(e_n), maxof(e_n), median(e_p), maxof(e_p), median(e_r),
                maxof(e_r), median(e_f), maxof(e_f));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  double n = 2;
  bool use_float = false, count = false;
  int npairs = 400, passes = 0;
  std::string flags = "1111";
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    auto next = [&] { return k + 1 < argc ? std::string(argv[++k]) : std::string(); };
    if (a == "--n") n = std::atof(next().c_str());
    else if (a == "--float") use_float = true;
    else if (a == "--count") count = true;
    else if (a == "--pairs") npairs = std::atoi(next().c_str());
    else if (a == "--passes") passes = std::atoi(next().c_str());
    else if (a == "--shortcuts") flags = next();
    else { std::fprintf(stderr, "bench_sq_solve: unknown option %s\n", a.c_str()); return 2; }
  }
  if (flags.size() != 4 || flags.find_first_not_of("01") != std::string::npos) {
    std::fprintf(stderr, "bench_sq_solve: --shortcuts takes four 0/1 flags, e.g. 1111\n");
    return 2;
  }
  const detail::SqShortcuts sc{flags[0] == '1', flags[1] == '1', flags[2] == '1', flags[3] == '1'};
  const auto pairs = make_pairs(npairs, n);
  return use_float ? run<float>(pairs, sc, passes, count, flags.c_str()) : run<D>(pairs, sc, passes, count, flags.c_str());
}
