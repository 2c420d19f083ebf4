// Wall forces on one particle: the drum's mantle and end plates, planes and triangle meshes, each
// a contact geometry (kernels/geometry/) and the same Hertz–Mindlin model as pairs, with one
// tangential spring per particle and wall slot. WallForces is a device functor the closing
// particle pass calls once per particle (kernels/engine/particle_pass.hpp); it owns no loop.
// Wall slots: the drum's mantle and its two end plates (0..2) when there is a drum, then the
// planes, then one slot per mesh.
#pragma once

#include <Kokkos_Core.hpp>

#include "core/particles.hpp"
#include "core/quat.hpp"
#include "kernels/forces/pair_force.hpp"
#include "kernels/forces/particle_stats.hpp"
#include "kernels/forces/sphere_pair.hpp"
#include "kernels/geometry/mesh_contact.hpp"
#include "kernels/geometry/mesh_superquadric.hpp"
#include "kernels/geometry/mesh_wall.hpp"
#include "kernels/geometry/superquadric_wall.hpp"
#include "kernels/geometry/walls.hpp"
#include "kernels/physics/contact_params.hpp"
#include "kernels/physics/hertz_mindlin.hpp"

namespace tumbler {

// Force of a wall on a particle from a WallTouch (any shape): Hertz–Mindlin with the wall's
// material, R* = radius of the particle's curvature at the contact, m* = m. The wall moves with
// velocity wall_velocity at the contact point and turns with wall_omega.
template <class Real>
KOKKOS_INLINE_FUNCTION PairForce<Real> wall_force(const WallTouch<Real>& t, const Vec3<Real>& xp, const Vec3<Real>& vp,
                                                  const Vec3<Real>& wp, const Vec3<Real>& wall_velocity,
                                                  const Vec3<Real>& wall_omega, Real r_eff, Real mass,
                                                  const PairParams<Real>& p, Vec3<Real>& xi, Real dt, Real inertia) {
  PairForce<Real> out{{}, {}, {}, Real(0), false, 0, 0};
  if (t.overlap <= Real(0)) { xi = Vec3<Real>{}; return out; }
  const Vec3<Real> contact = t.point + (Real(0.5) * t.overlap) * t.normal;
  const Vec3<Real> arm = contact - xp;
  const Vec3<Real> v_rel = vp + cross(wp, arm) - wall_velocity;
  const HertzForce<Real> h = hertz_mindlin(p, t.overlap, r_eff, mass, t.normal, v_rel, xi, dt);
  out.force_i = h.force;
  out.torque_i = cross(arm, h.force);
  // Rolling resistance acts on the rotation relative to the wall (a drum turns with ω_wall).
  if (p.rolling_friction > Real(0)) out.torque_i += rolling_torque(p.rolling_friction, r_eff, h.normal_force, wp - wall_omega, inertia, dt);
  out.touching = true;
  return out;
}

// The walls of a scene as the device sees them for one step (walls in double: contacts see them
// from each particle), with the per-particle springs.
template <class Real, class Exec, bool HasSQ>
struct WallForces {
  using mem = typename Exec::memory_space;
  Kokkos::View<const SpeciesParams<Real>*, mem> sp;
  Kokkos::View<const PairParams<Real>**, mem> pp;
  Kokkos::View<const PlaneWall<Position>*, mem> planes;
  DrumWall<Position> drum;
  bool has_drum = false;
  int nplanes = 0, nmeshes = 0, mesh_slot0 = 0;
  Kokkos::View<const MeshWall*, mem> mwalls;
  Kokkos::View<const MeshPose*, mem> mposes;
  Kokkos::View<const MeshTriangle<double>*, mem> mtris;
  Kokkos::View<const int*, mem> mcell_off, mcell_tris;
  MeshVertexEdges<double, mem> medges;
  Kokkos::View<Real**, mem> history;  // (particle, 3 x wall slot): tangential springs
  Real omega_d = 0;                   // the drum's angular velocity this step
  // A batch (kernels/engine/members.hpp): each member's drum turns at its own rate, and a member's
  // wall materials are its own rows (member m's material k is m member_materials + k, so a
  // particle's member is its material / member_materials). 0 outside a batch.
  Kokkos::View<const Real*, mem> member_omega;
  int member_materials = 0;
  KOKKOS_INLINE_FUNCTION int material_offset(const SpeciesParams<Real>& s) const {
    return member_materials > 0 ? s.material / member_materials * member_materials : 0;
  }
  Real dt = 0;
  bool bounding = false;              // curvature rule "bounding" (R* of the bounding sphere)

  // One wall contact with spring h (updated in place): adds to fi, ti and the statistics.
  struct Particle {
    const SpeciesParams<Real>& s;
    int i;
    Vec3<Real> vi, wi;
    Vec3<Real>& fi;
    Vec3<Real>& ti;
    detail::KickStats<Real>& st;
  };
  KOKKOS_INLINE_FUNCTION void add(const Particle& p, const WallTouch<Real>& touch, Real r_eff, int material, const Vec3<Real>& wall_v,
                                  const Vec3<Real>& wall_w, Vec3<Real>& h) const {
    const PairForce<Real> r = wall_force(touch, Vec3<Real>{}, p.vi, p.wi, wall_v, wall_w, r_eff, p.s.mass, pp(p.s.material, material), h, dt,
                                         min_inertia(p.s));
    if (r.touching) { p.fi += r.force_i; p.ti += r.torque_i; p.st.wall(touch.overlap / tmin(tmin(p.s.a, p.s.b), p.s.c), p.i); }
  }
  // A contact that keeps its spring in wall slot `slot`; a wall the particle does not touch
  // clears its spring once and leaves it alone after that.
  KOKKOS_INLINE_FUNCTION void apply(const Particle& p, const WallTouch<Real>& touch, Real r_eff, int slot, int material,
                                    const Vec3<Real>& wall_v, const Vec3<Real>& wall_w) const {
    const int i = p.i;
    if (!(touch.overlap > Real(0))) {
      if (history(i, 3 * slot) != Real(0) || history(i, 3 * slot + 1) != Real(0) || history(i, 3 * slot + 2) != Real(0))
        history(i, 3 * slot) = history(i, 3 * slot + 1) = history(i, 3 * slot + 2) = Real(0);
      return;
    }
    Vec3<Real> h{history(i, 3 * slot), history(i, 3 * slot + 1), history(i, 3 * slot + 2)};
    add(p, touch, r_eff, material, wall_v, wall_w, h);
    history(i, 3 * slot) = h.x; history(i, 3 * slot + 1) = h.y; history(i, 3 * slot + 2) = h.z;
  }
  // A plane seen from the particle (at the origin): sphere or superquadric geometry.
  KOKKOS_INLINE_FUNCTION WallTouch<Real> plane_touch(const SpeciesParams<Real>& s, bool sq, const Quat<Real>& qi, const PlaneWall<Real>& pw,
                                                     Real& r_eff) const {
    if constexpr (HasSQ) { if (sq) return superquadric_plane_touch(s, Vec3<Real>{}, qi, pw, r_eff, bounding); }
    return sphere_plane(Vec3<Real>{}, s.radius, pw);
  }

  // Every wall's force on particle i at xp (double), added to fi and ti. Wall contacts are
  // computed with the particle at the origin (walls.hpp, "seen from").
  KOKKOS_INLINE_FUNCTION void operator()(const Particle& p, const Vec3<Position>& xp, bool sq, const Quat<Real>& qi) const {
    Real r_eff = p.s.radius;
    if (has_drum) drum_walls(p, xp, sq, qi, r_eff);
    const int moff = material_offset(p.s);
    for (int k = 0; k < nplanes; ++k) {
      const WallTouch<Real> pt = plane_touch(p.s, sq, qi, plane_seen_from<Real>(planes(k), xp), r_eff);
      apply(p, pt, r_eff, (has_drum ? 3 : 0) + k, planes(k).material + moff, Vec3<Real>{}, Vec3<Real>{});
    }
    for (int m = 0; m < nmeshes; ++m) mesh_wall(p, xp, sq, qi, m, r_eff);
  }

  // The drum's mantle (slot 0) and end plates (1, 2), turning at omega_d.
  KOKKOS_INLINE_FUNCTION void drum_walls(const Particle& p, const Vec3<Position>& xp, bool sq, const Quat<Real>& qi, Real& r_eff) const {
    const SpeciesParams<Real>& s = p.s;
    const DrumWall<Real> dr = drum_seen_from<Real>(drum, xp);
    WallTouch<Real> m;
    if (!sq) m = touch_seen_from<Real>(sphere_mantle(xp, Position(s.radius), drum), xp);
    if constexpr (HasSQ) {
      if (sq) {
        // The centre's distance beyond the mantle radius, in double (superquadric_drum_contact).
        const Vec3<Position> rel = xp - drum.center;
        const Real excess = Real(norm(rel - dot(rel, drum.axis) * drum.axis) - drum.radius);
        m = superquadric_mantle_touch(s, Vec3<Real>{}, qi, dr, r_eff, bounding, &excess);
      }
    }
    const int moff = material_offset(s);
    const Real w = member_materials > 0 ? member_omega(moff / member_materials) : omega_d;
    const Vec3<Real> drum_w = w * dr.axis;
    apply(p, m, r_eff, 0, dr.mantle_material + moff, m.overlap > Real(0) ? drum_velocity(dr, w, m.point) : Vec3<Real>{}, drum_w);
    if (dr.end_plates) {
      for (int e = 0; e < 2; ++e) {
        const WallTouch<Real> pt = plane_touch(s, sq, qi, end_plate_seen_from<Real>(drum, e, xp), r_eff);
        apply(p, pt, r_eff, 1 + e, dr.end_material + moff, pt.overlap > Real(0) ? drum_velocity(dr, w, pt.point) : Vec3<Real>{}, drum_w);
      }
    }
  }

  // One triangle's contact with the particle (mesh body frame xbody), in the world frame relative
  // to the particle; overlap 0 when apart. Superquadrics: faces as planes (mesh_face_holds), convex
  // edges and vertices by the support function (kernels/geometry/mesh_superquadric.hpp).
  KOKKOS_INLINE_FUNCTION WallTouch<Real> triangle_touch(const SpeciesParams<Real>& s, bool sq, const Quat<Real>& qi, const MeshWall& mw,
                                                        const MeshPose& pose, const MeshTriangle<Position>& tri, const Vec3<Position>& xbody,
                                                        Real& tw_reff) const {
    WallTouch<Real> tw;
    if (!sq) {
      const MeshContact<Position> mc = mesh_triangle_contact(tri, medges, xbody, Position(s.radius));
      if (!(mc.overlap > Position(0))) return WallTouch<Real>{};
      tw.overlap = Real(mc.overlap);
      tw.normal = Vec3<Real>(mesh_direction_to_world(mw, pose, mc.normal));
      tw.point = Vec3<Real>(mesh_direction_to_world(mw, pose, mc.point - xbody));
    }
    if constexpr (HasSQ) {
      if (sq) {
        // Face contacts: the triangle's plane seen from the particle, accepted when the contact
        // point lies in the triangle's face region (docs/scenes.md).
        const Position height = dot(xbody - tri.v[0], tri.normal);
        if (!(height < Position(s.radius) && height > -Position(s.radius))) return WallTouch<Real>{};
        PlaneWall<Real> pw;
        pw.normal = Vec3<Real>(mesh_direction_to_world(mw, pose, tri.normal));
        pw.point = Vec3<Real>(mesh_direction_to_world(mw, pose, (-height) * tri.normal));
        tw = superquadric_plane_touch(s, Vec3<Real>{}, qi, pw, tw_reff, bounding);
        if (!(tw.overlap > Real(0))) return WallTouch<Real>{};  // apart from the plane: from its edges too
        if (!mesh_face_holds(tri, xbody + mesh_direction_to_body(mw, pose, Vec3<Position>(tw.point)))) {
          // Beyond the face: a convex edge or vertex of this triangle, if it owns one there.
          tw = superquadric_mesh_feature_touch<Real>(s, qi, tri, medges, mw, pose, xbody, tw_reff, bounding);
          if (!(tw.overlap > Real(0))) return WallTouch<Real>{};
        }
      }
    }
    return tw;
  }

  // Mesh m: the particle in the mesh's body frame, the triangles of its cell. One spring per mesh:
  // the deepest contact carries it (so it follows the particle from triangle to triangle); a
  // second contact with the same mesh (a concave corner) is evaluated without history.
  KOKKOS_INLINE_FUNCTION void mesh_wall(const Particle& p, const Vec3<Position>& xp, bool sq, const Quat<Real>& qi, int m, Real& r_eff) const {
    const MeshWall mw = mwalls(m);
    const MeshPose pose = mposes(m);
    const Vec3<Position> xbody = mesh_to_body(mw, pose, xp);
    const int cell = mw.cell_of(xbody);
    const Vec3<Real> mesh_w(pose.omega);
    WallTouch<Real> best;
    Vec3<Real> best_v;
    Real best_reff = p.s.radius;
    if (cell >= 0) {
      for (int c = mcell_off(cell); c < mcell_off(cell + 1); ++c) {
        Real tw_reff = p.s.radius;
        WallTouch<Real> tw = triangle_touch(p.s, sq, qi, mw, pose, mtris(mcell_tris(c)), xbody, tw_reff);
        if (!(tw.overlap > Real(0))) continue;
        Vec3<Real> vw(mesh_point_velocity(pose.velocity, pose.omega, mw.pivot, xp + Vec3<Position>(tw.point)));
        if (tw.overlap > best.overlap) {
          const WallTouch<Real> tt = best; best = tw; tw = tt;
          const Vec3<Real> tv = best_v; best_v = vw; vw = tv;
          const Real tr = best_reff; best_reff = tw_reff; tw_reff = tr;
        }
        if (tw.overlap > Real(0)) {
          Vec3<Real> fresh{};
          r_eff = tw_reff;
          add(p, tw, r_eff, mw.material + material_offset(p.s), vw, mesh_w, fresh);
        }
      }
    }
    r_eff = best_reff;
    apply(p, best, r_eff, mesh_slot0 + m, mw.material + material_offset(p.s), best_v, mesh_w);
  }
};

}  // namespace tumbler
