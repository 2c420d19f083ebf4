// How much SIMD lanes could buy the ellipsoid solve: the safeguarded Newton iteration of
// kernels/geometry/ellipsoid_pair.hpp (Perram & Wertheim's F'(l) = 0 on [0, 1]) written once over
// W pairs at a time in structure-of-arrays form, every lane running until all have converged, and
// timed at W = 1 (one pair at a time: the production loop's shape) and W = 4, 8, 16 (what AVX2's
// 4 doubles a register can vectorise). Pairs: the thesis's prolate 2:1 and oblate 6:1.5:6
// ellipsoids at 0.1-3% overlap with random orientations, warm-started from the multiplier of the
// production solver one step earlier (5 um and 2e-4 rad away), as on a settled bed.
//
//   bench_ellipsoid_lanes [--pairs P] [--passes K]
//
// Prints, per W: ns per solve (best of K passes), mean iterations of the batch (a batch runs as
// many as its slowest lane), and the largest |l - l_production| over the pairs (the same root).
// The frame set-up (A's frame, B^-1 = M diag(b^2) M^T) is done before timing for every W alike.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "kernels/geometry/superquadric_contact.hpp"

namespace {
using namespace tumbler;
using D = double;

struct Frames {  // structure of arrays, one entry per pair, in A's body frame
  std::vector<D> ax, ay, az, bxx, byy, bzz, bxy, bxz, byz, rx, ry, rz, l0, l_ref;
  void push(const Vec3<D>& a, const detail::Sym3<D>& b, const Vec3<D>& r, D l0_, D lref) {
    ax.push_back(a.x); ay.push_back(a.y); az.push_back(a.z);
    bxx.push_back(b.xx); byy.push_back(b.yy); bzz.push_back(b.zz); bxy.push_back(b.xy); bxz.push_back(b.xz); byz.push_back(b.yz);
    rx.push_back(r.x); ry.push_back(r.y); rz.push_back(r.z);
    l0.push_back(l0_); l_ref.push_back(lref);
  }
};

Frames make_frames(int count) {
  const SuperquadricShape<D> prolate{1.2e-3, 2.4e-3, 1.2e-3, 2, 2}, oblate{3e-3, 0.75e-3, 3e-3, 2, 2};
  std::mt19937 g(7);
  std::uniform_real_distribution<D> u(-1, 1), w(0, 1);
  auto random_quat = [&] { return quat_axis_angle(Vec3<D>{u(g), u(g), u(g)}, M_PI * w(g)); };
  const SqContactOptions<D> opt;
  Frames f;
  while (int(f.l0.size()) < count) {
    const SuperquadricShape<D> a = w(g) < 0.5 ? prolate : oblate, b = w(g) < 0.5 ? prolate : oblate;
    const Quat<D> qa = random_quat(), qb = random_quat();
    const Vec3<D> dir = normalized(Vec3<D>{u(g), u(g), u(g)});
    const D smallest = std::min({a.a, a.b, a.c, b.a, b.b, b.c});
    const D target = (0.001 + 0.03 * w(g)) * smallest;
    D lo = 0, hi = 1e-2;
    for (int k = 0; k < 80; ++k) {
      const D mid = 0.5 * (lo + hi);
      const auto r = superquadric_contact(a, Vec3<D>{}, qa, b, mid * dir, qb, opt, {});
      if (r.contact && r.overlap > target) lo = mid; else hi = mid;
    }
    const Vec3<D> xb = lo * dir, xb_prev = xb - 5e-6 * normalized(Vec3<D>{u(g), u(g), u(g)});
    const Quat<D> qb_prev = quat_axis_angle(Vec3<D>{u(g), u(g), u(g)}, 2e-4) * qb;
    const auto prev = superquadric_contact(a, Vec3<D>{}, qa, b, xb_prev, qb_prev, opt, {});
    const auto now = superquadric_contact(a, Vec3<D>{}, qa, b, xb, qb, opt, prev.warm);
    if (!(prev.warm.lambda > 0) || !(now.warm.lambda > 0)) continue;
    // A's frame: B's centre and orientation relative to A.
    const detail::Mat3<D> mb = detail::rotation_matrix(conj(qa) * qb);
    const Vec3<D> cb = rotate_inv(qa, xb);
    const detail::Sym3<D> binv = detail::congruence(mb, detail::Sym3<D>(b.a * b.a, b.b * b.b, b.c * b.c, 0, 0, 0));
    f.push({a.a * a.a, a.b * a.b, a.c * a.c}, binv, cb, 1 / (1 + prev.warm.lambda), 1 / (1 + now.warm.lambda));
  }
  return f;
}

// W pairs from `first`: the safeguarded Newton iteration on F'(l), every lane branch-free, the
// batch ending when all lanes meet |G_A - G_B| <= tol. Returns the batch's iterations.
template <int W>
int solve_lanes(const Frames& f, int first, D tol, int budget, D* l_out) {
  D l[W], lo[W], hi[W];
  int done[W];
  for (int q = 0; q < W; ++q) { l[q] = f.l0[first + q]; lo[q] = 0; hi[q] = 1; done[q] = 0; }
  const D* ax_ = f.ax.data() + first; const D* ay_ = f.ay.data() + first; const D* az_ = f.az.data() + first;
  const D* bxx_ = f.bxx.data() + first; const D* byy_ = f.byy.data() + first; const D* bzz_ = f.bzz.data() + first;
  const D* bxy_ = f.bxy.data() + first; const D* bxz_ = f.bxz.data() + first; const D* byz_ = f.byz.data() + first;
  const D* rx_ = f.rx.data() + first; const D* ry_ = f.ry.data() + first; const D* rz_ = f.rz.data() + first;
  int it = 0;
  for (;; ++it) {
    int stopped = 0;
#pragma omp simd reduction(+ : stopped)
    for (int q = 0; q < W; ++q) {
      const D lq = l[q], m = 1 - lq;
      const D ax = ax_[q], ay = ay_[q], az = az_[q];
      const D bxx = bxx_[q], byy = byy_[q], bzz = bzz_[q], bxy = bxy_[q], bxz = bxz_[q], byz = byz_[q];
      const D rx = rx_[q], ry = ry_[q], rz = rz_[q];
      // C = (1 - l) A^-1 + l B^-1 and its inverse by the adjugate.
      const D cxx = m * ax + lq * bxx, cyy = m * ay + lq * byy, czz = m * az + lq * bzz;
      const D cxy = lq * bxy, cxz = lq * bxz, cyz = lq * byz;
      const D ixx = cyy * czz - cyz * cyz, ixy = cxz * cyz - cxy * czz, ixz = cxy * cyz - cxz * cyy;
      const D iyy = cxx * czz - cxz * cxz, iyz = cxy * cxz - cxx * cyz, izz = cxx * cyy - cxy * cxy;
      const D inv_det = 1 / (cxx * ixx + cxy * ixy + cxz * ixz);
      const D ux = (ixx * rx + ixy * ry + ixz * rz) * inv_det;
      const D uy = (ixy * rx + iyy * ry + iyz * rz) * inv_det;
      const D uz = (ixz * rx + iyz * ry + izz * rz) * inv_det;
      const D aux = ax * ux, auy = ay * uy, auz = az * uz;
      const D bux = bxx * ux + bxy * uy + bxz * uz, buy = bxy * ux + byy * uy + byz * uz, buz = bxz * ux + byz * uy + bzz * uz;
      const D a = ux * aux + uy * auy + uz * auz, b = ux * bux + uy * buy + uz * buz;
      const D f1 = m * a * m - lq * lq * b;
      const int conv = std::fabs(m * std::sqrt(a) - lq * std::sqrt(b)) <= tol ? 1 : 0;
      // F'' from u' = -C^-1 (B^-1 - A^-1) u.
      const D wx = bux - aux, wy = buy - auy, wz = buz - auz;
      const D dux = -(ixx * wx + ixy * wy + ixz * wz) * inv_det;
      const D duy = -(ixy * wx + iyy * wy + iyz * wz) * inv_det;
      const D duz = -(ixz * wx + iyz * wy + izz * wz) * inv_det;
      const D da = 2 * (aux * dux + auy * duy + auz * duz), db = 2 * (bux * dux + buy * duy + buz * duz);
      const D f2 = -2 * (m * a + lq * b) + m * m * da - lq * lq * db;
      const D nlo = f1 > 0 ? lq : lo[q], nhi = f1 > 0 ? hi[q] : lq;
      D next = f2 < 0 ? lq - f1 / f2 : D(0.5) * (nlo + nhi);
      next = (next > nlo && next < nhi) ? next : D(0.5) * (nlo + nhi);
      const int stop = done[q] | conv;
      l[q] = stop ? lq : next;
      lo[q] = stop ? lo[q] : nlo;
      hi[q] = stop ? hi[q] : nhi;
      done[q] = stop;
      stopped += stop;
    }
    if (stopped == W || it >= budget) break;
  }
  for (int q = 0; q < W; ++q) l_out[first + q] = l[q];
  return it;
}

template <int W>
void run(const Frames& f, int passes) {
  const int n = int(f.l0.size()) / W * W;
  const SqContactOptions<D> opt;
  const int budget = opt.max_iterations + opt.fallback_iterations;
  std::vector<D> l(f.l0.size());
  double best = INFINITY;
  long iterations = 0;
  for (int p = 0; p < passes; ++p) {
    iterations = 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < n; k += W) iterations += solve_lanes<W>(f, k, opt.tolerance, budget, l.data());
    const auto t1 = std::chrono::steady_clock::now();
    best = std::min(best, std::chrono::duration<double>(t1 - t0).count());
  }
  double worst = 0;
  for (int k = 0; k < n; ++k) worst = std::max(worst, std::fabs(l[k] - f.l_ref[k]));
  std::printf("{\"lanes\": %d, \"pairs\": %d, \"ns_per_solve\": %.1f, \"batch_iterations_mean\": %.2f, \"max_l_difference\": %.2e}\n", W,
              n, 1e9 * best / n, double(iterations) * W / n, worst);
}

}  // namespace

int main(int argc, char** argv) {
  int npairs = 4096, passes = 20;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    auto next = [&] { return k + 1 < argc ? std::atoi(argv[++k]) : 0; };
    if (a == "--pairs") npairs = next();
    else if (a == "--passes") passes = next();
    else { std::fprintf(stderr, "bench_ellipsoid_lanes: unknown option %s (valid: --pairs P, --passes K)\n", a.c_str()); return 2; }
  }
  if (npairs < 16 || passes < 1) { std::fprintf(stderr, "bench_ellipsoid_lanes: --pairs >= 16 and --passes >= 1\n"); return 2; }
  const Frames f = make_frames(npairs);
  run<1>(f, passes);
  run<4>(f, passes);
  run<8>(f, passes);
  run<16>(f, passes);
  return 0;
}
