// Particle-wall contacts: which particles need a wall query this step (the gap budgets), the query (shell and
// lids directly, lifters through the geometry layer's WallQuery), the history slots of each wall feature, and
// the wall torque, work and lifter loads.
#include <algorithm>
#include <cmath>

#include "dem/engine.hpp"

namespace liftopt::dem::kernel {

void Engine::end_wall_slot(int i, WallSlot& s, StepAcc& acc) {
  const int kind = s.kind + 1;
  s.diss += s.ut;
  acc.diss[2][kind] += s.ut;
  if (s.kind == slot_lifter && s.index >= 0 && s.index < n_lifters_) acc.lifter_dissipated_J[s.index] += s.ut;
  if (measuring_) {
    const double now = abs_time();
    Collision c{static_cast<PairKind>(kind), s.index, input_index_[i], -1, static_cast<float>(s.t_begin - window_start_time()),
                static_cast<float>(now - s.t_begin), static_cast<float>(s.diss), s.fmax};
    acc.ended.push_back(c);
  }
  s.kind = slot_free;
}

template <class Model, bool Roll>
void Engine::wall_contact(int i, int kind, int index, int feature, double gap, double nx, double ny, double nz,
                          const Pos& p, const Vel& v, StepAcc& acc, ThreadBatch& tb, int& nb) {
  WallSlot* sl = &wall_slots_[static_cast<std::size_t>(input_index_[i]) * wall_slots];
  // the history of this wall feature: same wall, index and feature (face or corner); failing that, a contact with
  // the same wall and index whose normal is within 73 degrees, which carries the history over an edge as the
  // ball rolls from a face onto the corner (the slots in use are the first wall_slots_used_[i], see gather_walls)
  const int na = wall_slots_used_[i];
  int best = -1;
  double best_dot = 0.3;
  for (int k = 0; k < na; ++k) {
    if (sl[k].seen || sl[k].kind != kind || sl[k].index != index) continue;
    if (sl[k].feature == feature) {
      best = k;
      break;
    }
    const double dot = sl[k].nx * nx + sl[k].ny * ny + sl[k].nz * nz;
    if (dot > best_dot) best_dot = dot, best = k;
  }
  if (best < 0) {
    if (na >= wall_slots) {
      acc.error(2, i, wall_slots + 1);
      return;
    }
    best = na;
    wall_slots_used_[i] = static_cast<std::uint8_t>(na + 1);
    WallSlot& s = sl[best];
    s = WallSlot{};
    s.kind = static_cast<std::int8_t>(kind);
    s.index = static_cast<std::int16_t>(index);
    s.t_begin = abs_time();
    ++acc.begun[kind + 1];
  }
  WallSlot& s = sl[best];
  s.seen = true;
  s.feature = static_cast<std::int16_t>(feature);
  s.nx = static_cast<float>(nx), s.ny = static_cast<float>(ny), s.nz = static_cast<float>(nz);
  const double delta = p.r - gap;
  if (delta > settings_.overlap_limit_fraction * p.r) acc.error(1, i, delta / p.r);
  const double a = p.r - 0.5 * delta;
  const double cpx = p.x - a * nx, cpy = p.y - a * ny;  // contact point (its z does not enter)
  const double w = kind != slot_plane ? omega_rad_s_ : 0;
  // wall surface velocity omega ez x r_c (core/frame.hpp)
  const double vwx = -w * cpy, vwy = w * cpx;
  const Vel& u = vel_full_step_[i];
  ContactBatch& B = tb.law;
  const int c = nb++;
  B.at(b_nx, c) = nx, B.at(b_ny, c) = ny, B.at(b_nz, c) = nz;
  B.at(b_delta, c) = delta, B.at(b_reff, c) = p.r, B.at(b_meff, c) = mass_kg_[i];
  B.at(b_ai, c) = a, B.at(b_aj, c) = 0;
  B.at(b_dvx, c) = v.vx - vwx, B.at(b_dvy, c) = v.vy - vwy, B.at(b_dvz, c) = v.vz;
  B.at(b_wix, c) = v.wx, B.at(b_wiy, c) = v.wy, B.at(b_wiz, c) = v.wz;
  B.at(b_wjx, c) = 0, B.at(b_wjy, c) = 0, B.at(b_wjz, c) = w;
  B.at(b_dux, c) = u.vx - vwx, B.at(b_duy, c) = u.vy - vwy, B.at(b_duz, c) = u.vz;
  B.at(b_qix, c) = u.wx, B.at(b_qiy, c) = u.wy, B.at(b_qiz, c) = u.wz;
  B.at(b_qjx, c) = 0, B.at(b_qjy, c) = 0, B.at(b_qjz, c) = w;
  B.at(b_sx, c) = s.sx, B.at(b_sy, c) = s.sy, B.at(b_sz, c) = s.sz, B.at(b_ut, c) = s.ut;
  const int mat = kind == slot_plane   ? scene_.planes[index].material
                  : kind == slot_lifter ? lifter_material_[index]
                                        : mill_material_[kind];
  B.set_const(c, pair_const_[material_[i] * n_materials_ + mat]);
  tb.i[c] = i, tb.slot[c] = &s, tb.cpx[c] = cpx, tb.cpy[c] = cpy, tb.w[c] = w;
}

template <class Model, bool Roll>
void Engine::flush_walls(ThreadBatch& tb, int& nb, StepAcc& acc, FT* F, std::uint8_t* C) {
  contact_law<Model, Roll>(tb.law, nb, dt_s_);
  constexpr int S = batch_size;
  const double* v = tb.law.v;
  for (int c = 0; c < nb; ++c) {
    const int i = tb.i[c];
    WallSlot& s = *tb.slot[c];
    const int kind = s.kind, index = s.index, pk = kind + 1;
    const double fx = v[b_fx * S + c], fy = v[b_fy * S + c], fz = v[b_fz * S + c], mz = v[b_mz * S + c];
    FT& f = F[i];
    f.fx += fx, f.fy += fy, f.fz += fz;
    f.tx += v[b_tix * S + c], f.ty += v[b_tiy * S + c], f.tz += v[b_tiz * S + c];
    // torque of the wall on the charge about +z (seed 003 eq 5) and the wall's work over the step by its actual
    // displacement R(w dt) r_c - r_c (seed 000 eq 1)
    const double cpx = tb.cpx[c], cpy = tb.cpy[c], w = tb.w[c];
    acc.torque[kind] += cpx * fy - cpy * fx + mz;
    if (kind != slot_plane) {
      const double ux = cos_step_angle_minus_1_ * cpx - sin_step_angle_ * cpy, uy = sin_step_angle_ * cpx + cos_step_angle_minus_1_ * cpy;
      acc.wall_power_W += (fx * ux + fy * uy) / dt_s_ + mz * w;
    }
    const double c_nd = v[b_dnd * S + c], c_td = v[b_dtd * S + c], c_sf = v[b_dsf * S + c], c_rf = v[b_drf * S + c];
    acc.diss[0][pk] += c_nd, acc.diss[1][pk] += c_td, acc.diss[2][pk] += c_sf, acc.diss[3][pk] += c_rf;
    s.sx = v[b_sx * S + c], s.sy = v[b_sy * S + c], s.sz = v[b_sz * S + c], s.ut = v[b_ut * S + c];
    acc.elastic_energy_J += v[b_un * S + c] + s.ut;
    ++acc.contacts_ball_wall;
    if (kind == slot_lifter && index >= 0 && index < n_lifters_) {
      acc.lifter_force_N[3 * index] += fx, acc.lifter_force_N[3 * index + 1] += fy, acc.lifter_force_N[3 * index + 2] += fz;
      acc.lifter_dissipated_J[index] += c_nd + c_sf;
    }
    s.diss += c_nd + c_td + c_sf + c_rf;
    s.fn = static_cast<float>(v[b_fn * S + c]);
    s.ft = static_cast<float>(v[b_ft2 * S + c]);
    s.fmax = std::max(s.fmax, s.fn);
    C[i] = 1;
  }
  nb = 0;
}

template <class Model, bool Roll>
void Engine::wall_forces(int lo, int hi, StepAcc& acc, ThreadBatch& tb, FT* F, std::uint8_t* C, int* todo) {
  // pass 1, branch-free: the particles that touch a wall or may have come within reach of one since their last
  // query (walls_due, which gather_walls asks again); in a charge most particles are neither, and a
  // per-particle branch on it is mispredicted as often as a neighbour test
  int nt = 0;
  if (!wall_query_ || !scene_.planes.empty()) {
    for (int i = lo; i < hi; ++i) todo[nt++] = i;
  } else {
    for (int i = lo; i < hi; ++i) {
      const WallsDue due = walls_due(i);
      todo[nt] = i;
      nt += (wall_slots_used_[i] != 0) | due.shell | due.lifter;
    }
  }
  int nb = 0;
  for (int a = 0; a < nt; ++a) {
    // the wall slots are stored by input index, which the sort by cell scatters: fetch a few particles ahead
    // (their first use, the check of the slot kinds, was the one hot spot of gather_walls)
    if (a + 4 < nt) {
      const WallSlot* ahead = &wall_slots_[static_cast<std::size_t>(input_index_[todo[a + 4]]) * wall_slots];
      __builtin_prefetch(&ahead[0].kind, 1);
      __builtin_prefetch(&ahead[1].kind, 1);
    }
    gather_walls<Model, Roll>(todo[a], acc, tb, nb);
    if (nb > batch_size - wall_slots) flush_walls<Model, Roll>(tb, nb, acc, F, C);
  }
  flush_walls<Model, Roll>(tb, nb, acc, F, C);
}

// Re-query the walls only when the particle may have come within reach since the last query. Shell and lids
// are rotation-invariant, so for them only the particle's own displacement |x - x_q| counts against the gap
// budget b0 = gap - r at the query; the lifters also move, by at most omega R per second, which their own
// budget lb0 (from the last full query) pays for. Branch-free (a NaN position counts as due).
inline Engine::WallsDue Engine::walls_due(int i) const {
  const WallBudget& wb = wall_budget_[i];
  const Pos& q = pos_m_[i];
  const double ex = q.x - wb.x_m, ey = q.y - wb.y_m, ez = q.z - wb.z_m;
  const double lb = wb.lifter_gap_budget_m - omega_rad_s_ * shell_radius_m_ * dt_s_ * static_cast<double>(step_ - wb.lifter_query_step);
  const double fx = q.x - wb.lifter_x_m, fy = q.y - wb.lifter_y_m, fz = q.z - wb.lifter_z_m;
  const bool shell = !(ex * ex + ey * ey + ez * ez < wb.gap_budget_m * wb.gap_budget_m) | (wb.gap_budget_m <= 0);
  const bool lifter = (n_lifters_ > 0) & (!(fx * fx + fy * fy + fz * fz < lb * lb) | (lb <= 0));
  return {shell, lifter};
}

template <class Model, bool Roll>
void Engine::gather_walls(int i, StepAcc& acc, ThreadBatch& tb, int& nb) {
  WallSlot* sl = &wall_slots_[static_cast<std::size_t>(input_index_[i]) * wall_slots];
  const bool any = wall_slots_used_[i] != 0;
  if (any) {
    // the slots in use are kept at the front: close the holes the contacts that ended last step left (no batch
    // entry points into this particle's slots now)
    int live = 0;
    for (int k = 0; k < wall_slots_used_[i]; ++k)
      if (sl[k].kind != slot_free) {
        if (live != k) {
          sl[live] = sl[k];
          sl[k].kind = slot_free;
        }
        sl[live++].seen = false;
      }
    wall_slots_used_[i] = static_cast<std::uint8_t>(live);
  }
  // a particle touching a wall is queried every step (its contacts must be met again or ended)
  bool query = false, full = false;
  if (wall_query_) {
    const WallsDue due = walls_due(i);
    full = due.lifter;
    query = any || due.shell || full;
  }
  if (!any && !query && scene_.planes.empty()) return;
  const Pos p = pos_m_[i];
  const Vel v = vel_[i];
  for (int k = 0; k < static_cast<int>(scene_.planes.size()); ++k) {
    const Plane& pl = scene_.planes[k];
    const Vec3& nn = pl.normal;
    const double gap = (p.x - pl.point_m.x()) * nn.x() + (p.y - pl.point_m.y()) * nn.y() + (p.z - pl.point_m.z()) * nn.z();
    if (gap < p.r) wall_contact<Model, Roll>(i, slot_plane, k, 0, gap, nn.x(), nn.y(), nn.z(), p, v, acc, tb, nb);
  }
  if (query && !full) {
    // no lifter within reach: the shell is the cylinder rho = R and the lids the planes z = 0, L
    // (core/frame.hpp), exactly what WallQuery reports away from lifters, and rotation-invariant, so they are
    // evaluated in the lab frame directly
    const double range = p.r + skin_m_;
    double min_gap = range;
    const double rho = std::sqrt(p.x * p.x + p.y * p.y), gs = shell_radius_m_ - rho;
    min_gap = std::min(min_gap, gs);
    if (gs < p.r) wall_contact<Model, Roll>(i, slot_shell, 0, 0, gs, -p.x / rho, -p.y / rho, 0, p, v, acc, tb, nb);
    if (!periodic_) {
      const double g0 = p.z, g1 = mill_length_m_ - p.z;
      min_gap = std::min({min_gap, g0, g1});
      if (g0 < p.r) wall_contact<Model, Roll>(i, slot_lid, 0, 0, g0, 0, 0, 1, p, v, acc, tb, nb);
      if (g1 < p.r) wall_contact<Model, Roll>(i, slot_lid, 1, 0, g1, 0, 0, -1, p, v, acc, tb, nb);
    }
    WallBudget& wb = wall_budget_[i];
    wb.x_m = p.x, wb.y_m = p.y, wb.z_m = p.z, wb.gap_budget_m = min_gap - p.r;
  } else if (query) {
    // mill frame = lab frame rotated by theta: p_mill = R(-theta) p
    double zm = p.z;
    if (periodic_) zm -= period_length_m_ * std::floor(zm / period_length_m_);
    const Vec3 pm(cos_mill_angle_ * p.x + sin_mill_angle_ * p.y, -sin_mill_angle_ * p.x + cos_mill_angle_ * p.y, zm);
    const double range = p.r + skin_m_;
    geometry::WallContacts wc;
    wall_query_->query(pm, range, wc);
    double min_gap = range, min_lifter = range;
    for (const geometry::WallContact& c : wc) {
      if (c.kind == geometry::WallKind::lifter) {
        min_lifter = std::min(min_lifter, c.gap_m);
      } else {
        min_gap = std::min(min_gap, c.gap_m);
      }
      if (c.gap_m >= p.r) continue;
      const double nx = cos_mill_angle_ * c.normal.x() - sin_mill_angle_ * c.normal.y(), ny = sin_mill_angle_ * c.normal.x() + cos_mill_angle_ * c.normal.y();
      wall_contact<Model, Roll>(i, static_cast<int>(c.kind), c.index, c.feature, c.gap_m, nx, ny, c.normal.z(), p, v, acc, tb, nb);
    }
    wall_budget_[i] = WallBudget{p.x, p.y, p.z, min_gap - p.r, p.x, p.y, p.z, min_lifter - p.r, step_};
  }
  // contacts not met this step have ended; their slots become holes until the next step (a batch entry may
  // point at the slots that are still in use)
  for (int k = 0; k < wall_slots_used_[i]; ++k)
    if (sl[k].kind != slot_free && !sl[k].seen) end_wall_slot(i, sl[k], acc);
}


// the instantiations step() dispatches to
template void Engine::wall_forces<HertzMindlinModel, true>(int, int, StepAcc&, ThreadBatch&, FT*, std::uint8_t*, int*);
template void Engine::wall_forces<HertzMindlinModel, false>(int, int, StepAcc&, ThreadBatch&, FT*, std::uint8_t*, int*);
template void Engine::wall_forces<LinearSpringDashpot, true>(int, int, StepAcc&, ThreadBatch&, FT*, std::uint8_t*, int*);
template void Engine::wall_forces<LinearSpringDashpot, false>(int, int, StepAcc&, ThreadBatch&, FT*, std::uint8_t*, int*);

}  // namespace liftopt::dem::kernel
