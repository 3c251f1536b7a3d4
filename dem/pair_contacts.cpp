// Particle-particle contacts: the near list, the per-step screen, the batched law over the touching pairs and
// the scatter of its results into the block's sums.
#include <algorithm>
#include <cmath>

#include "dem/engine.hpp"
#include "dem/vec4.hpp"

namespace liftopt::dem::kernel {

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
// The near list: of the neighbour pairs [k0, k1), those within r_i + r_j + near_skin now or touching last step,
// in order, into near (returns how many). While no particle has moved near_skin / 2 since, no pair outside it can
// touch (nor can have touched), so the per-step screen runs over it alone and finds the same pairs. In a periodic
// slice, W[k] is pair k's image (Engine::pair_wrap_) and L the period.
template <bool Periodic>
int build_near(const Pos* P, const int* PI, const int* PJ, const std::int8_t* W, double L,
               const std::uint8_t* touch, int k0, int k1, double near_skin, int* near) {
  int nn = 0;
  for (int k = k0; k < k1; ++k) {
    const Pos& a = P[PI[k]];
    const Pos& b = P[PJ[k]];
    double dz = a.z - b.z;
    if constexpr (Periodic) dz -= L * W[k];
    const double dx = a.x - b.x, dy = a.y - b.y, reach = a.r + b.r + near_skin;
    near[nn] = k;
    nn += (dx * dx + dy * dy + dz * dz < reach * reach) | touch[k];
  }
  return nn;
}

// Pass 1 of pair_forces: of the pairs of the near list, the indices of those that touch now or touched last step,
// into act (returns how many). Four pairs at a time: their positions (x, y, z, r) are loaded as 4-vectors and
// transposed, so d^2 = (dx^2 + dy^2) + dz^2 and r_i + r_j are formed as in the scalar test (the tail, and pass
// 2), and the same pairs are chosen, bit for bit. In a periodic slice dz is (z_i - z_j) - L W[k], as in pass 2.
template <bool Periodic>
[[gnu::always_inline]] inline int screen_near_impl(const Pos* P, const int* PI, const int* PJ, const std::int8_t* W,
                                                   double L, const std::uint8_t* touch, const int* near, int nn,
                                                   int* act) {
  int na = 0, a = 0;
  for (; a + 4 <= nn; a += 4) {
    v4d q[4], s[4];
    for (int l = 0; l < 4; ++l) {
      const int k = near[a + l];
      const v4d x = load4(&P[PI[k]].x), y = load4(&P[PJ[k]].x);
      v4d d = x - y;
      if constexpr (Periodic) d -= v4d{0, 0, L * W[k], 0};
      q[l] = d * d;
      s[l] = x + y;
    }
    const v4d t0 = __builtin_shuffle(q[0], q[1], v4l{0, 4, 2, 6}), t1 = __builtin_shuffle(q[0], q[1], v4l{1, 5, 3, 7});
    const v4d t2 = __builtin_shuffle(q[2], q[3], v4l{0, 4, 2, 6}), t3 = __builtin_shuffle(q[2], q[3], v4l{1, 5, 3, 7});
    const v4d x2 = __builtin_shuffle(t0, t2, v4l{0, 1, 4, 5}), z2 = __builtin_shuffle(t0, t2, v4l{2, 3, 6, 7});
    const v4d y2 = __builtin_shuffle(t1, t3, v4l{0, 1, 4, 5});
    const v4d u = __builtin_shuffle(s[0], s[1], v4l{1, 5, 3, 7}), w = __builtin_shuffle(s[2], s[3], v4l{1, 5, 3, 7});
    const v4d rs = __builtin_shuffle(u, w, v4l{2, 3, 6, 7});
    const v4l hit = (x2 + y2) + z2 < rs * rs;
    for (int l = 0; l < 4; ++l) {
      const int k = near[a + l];
      act[na] = k;
      na += static_cast<int>(hit[l] & 1) | touch[k];
    }
  }
  for (; a < nn; ++a) {
    const int k = near[a];
    const Pos& x = P[PI[k]];
    const Pos& y = P[PJ[k]];
    double dz = x.z - y.z;
    if constexpr (Periodic) dz -= L * W[k];
    const double dx = x.x - y.x, dy = x.y - y.y, rs = x.r + y.r;
    act[na] = k;
    na += (dx * dx + dy * dy + dz * dz < rs * rs) | touch[k];
  }
  return na;
}

[[gnu::target_clones("avx2", "default")]] int screen_near(const Pos* P, const int* PI, const int* PJ,
                                                          const std::uint8_t* touch, const int* near, int nn, int* act) {
  return screen_near_impl<false>(P, PI, PJ, nullptr, 0, touch, near, nn, act);
}
[[gnu::target_clones("avx2", "default")]] int screen_near_periodic(const Pos* P, const int* PI, const int* PJ,
                                                                   const std::int8_t* W, double L,
                                                                   const std::uint8_t* touch, const int* near, int nn,
                                                                   int* act) {
  return screen_near_impl<true>(P, PI, PJ, W, L, touch, near, nn, act);
}

#pragma GCC diagnostic pop

template <class Model, bool Roll, bool Periodic>
void Engine::pair_forces(int t, int b, StepAcc& acc) {
  FT* F = force_.data();
  std::uint8_t* C = touched_.data();
  ThreadBatch& tb = *thread_batch_[t];
  const int i_end = block_begin_[b + 1];  // a j from here on belongs to a later block: its share goes to cross
  const int sink = n_particles_ + t;  // this thread's dummy slot of force_, for the shares that go to cross instead
  CrossForce* cross = nullptr;  // sized below, once the contact count is known
  int n_cross = 0;
  ContactBatch& B = tb.law;
  const double dt = dt_s_, L = period_length_m_;
  const double lim = settings_.overlap_limit_fraction;
  const double now = abs_time(), t0 = window_start_time();
  double d_nd = 0, d_td = 0, d_sf = 0, d_rf = 0, elastic_energy_J = 0;
  int contacts = 0, begun = 0;
  const Pos* P = pos_m_.data();
  const Vel* V = vel_.data();
  const Vel* U = vel_full_step_.data();
  const int* PJ = pair_j_.data();
  std::uint8_t* ptouch = pair_touching_.data();
  const int k0 = pair_begin_[block_begin_[b]], k1 = pair_begin_[i_end];
  int* act = active_pairs_.data() + k0;
  int nb = 0;
  // the law over the batch, then its forces and histories back to the particles and pairs (in contact order)
  auto flush = [&]() __attribute__((always_inline)) {
    contact_law<Model, Roll>(B, nb, dt);
    constexpr int S = batch_size;
    const double* v = B.v;
    for (int c = 0; c < nb; ++c) {
      const int i = tb.i[c], j = tb.j[c];
      FT& fi = F[i];
      const double fx = v[b_fx * S + c], fy = v[b_fy * S + c], fz = v[b_fz * S + c];
      fi.fx += fx, fi.fy += fy, fi.fz += fz;
      fi.tx += v[b_tix * S + c], fi.ty += v[b_tiy * S + c], fi.tz += v[b_tiz * S + c];
      C[i] = 1;
      // j's share: into j's sum if j is in this block, else into cross (branch-free: which one is a coin toss
      // the branch predictor loses; the other write goes to the sink or is overwritten)
      const bool later = j >= i_end;
      const int jj = later ? sink : j;
      FT& fj = F[jj];
      const double tjx = v[b_tjx * S + c], tjy = v[b_tjy * S + c], tjz = v[b_tjz * S + c];
      fj.fx -= fx, fj.fy -= fy, fj.fz -= fz;
      fj.tx += tjx, fj.ty += tjy, fj.tz += tjz;
      C[jj] = 1;
      cross[n_cross] = CrossForce{-fx, -fy, -fz, tjx, tjy, tjz, j};
      n_cross += later;
      PairState& st = pair_state_[tb.k[c]];
      st.sx = v[b_sx * S + c], st.sy = v[b_sy * S + c], st.sz = v[b_sz * S + c], st.ut = v[b_ut * S + c];
      const double c_nd = v[b_dnd * S + c], c_td = v[b_dtd * S + c], c_sf = v[b_dsf * S + c], c_rf = v[b_drf * S + c];
      d_nd += c_nd, d_td += c_td, d_sf += c_sf, d_rf += c_rf;
      elastic_energy_J += v[b_un * S + c] + st.ut;
      st.diss += c_nd + c_td + c_sf + c_rf;
      st.fn = static_cast<float>(v[b_fn * S + c]);
      st.ft = static_cast<float>(v[b_ft2 * S + c]);
      st.fmax = std::max(st.fmax, st.fn);
    }
    contacts += nb;
    nb = 0;
  };
  // pass 1, branch-free and over the thread's whole pair range at once (a loop per particle would end in a
  // mispredicted exit every few pairs): the pairs that touch now or touched last step (whether a neighbour
  // touches is a coin toss the branch predictor loses; the compacted list is then processed with predictable
  // branches)
  const int* PI = pair_i_.data();
  int na = 0;
  const std::int8_t* W = pair_wrap_.data();
  {
    int* near = near_pairs_.data() + k0;
    if (near_rebuild_due_) near_count_[b] = build_near<Periodic>(P, PI, PJ, W, L, ptouch, k0, k1, near_skin_m_, near);
    na = Periodic ? screen_near_periodic(P, PI, PJ, W, L, ptouch, near, near_count_[b], act)
                  : screen_near(P, PI, PJ, ptouch, near, near_count_[b], act);
  }
  if (cross_[b].size() < static_cast<std::size_t>(na)) cross_[b].resize(na);
  cross = cross_[b].data();
  // pass 2: gather the touching pairs into the batch; end the contacts that have just come apart
  for (int a = 0; a < na; ++a) {
    const int k = act[a];
    const int i = PI[k], j = PJ[k];
    const Pos& pi = P[i];
    const Pos& pj = P[j];
    {
      const double dx = pi.x - pj.x, dy = pi.y - pj.y;
      double dz = pi.z - pj.z;
      if constexpr (Periodic) dz -= L * W[k];
      const double d2 = dx * dx + dy * dy + dz * dz, rs = pi.r + pj.r;
      PairState& st = pair_state_[k];
      if (d2 >= rs * rs) {
        ptouch[k] = 0;
        if (st.touching) {
          // contact over: leftover tangential spring energy is lost with it
          st.diss += st.ut;
          d_sf += st.ut;
          if (measuring_) {
            Collision c{PairKind::ball_ball, -1, std::min(input_index_[i], input_index_[j]), std::max(input_index_[i], input_index_[j]),
                        static_cast<float>(st.t_begin - t0), static_cast<float>(now - st.t_begin),
                        static_cast<float>(st.diss), st.fmax};
            acc.ended.push_back(c);
          }
          st = PairState{};
        }
        continue;
      }
      const double d = std::sqrt(d2), invd = 1 / d;
      const double delta = rs - d;
      if (delta > lim * std::min(pi.r, pj.r)) acc.error(1, std::min(i, j), delta / std::min(pi.r, pj.r));
      if (!st.touching) {
        st = PairState{};
        st.touching = 1;
        ptouch[k] = 1;
        st.t_begin = now;
        ++begun;
      }
      const Vel& vi = V[i];
      const Vel& ui = U[i];
      const Vel& vj = V[j];
      const Vel& uj = U[j];
      const double mi = mass_kg_[i], mj = mass_kg_[j];
      const int c = nb;
      B.at(b_nx, c) = dx * invd, B.at(b_ny, c) = dy * invd, B.at(b_nz, c) = dz * invd;
      B.at(b_delta, c) = delta;
      {  // R* = ri rj / (ri + rj), m* = mi mj / (mi + mj) with one division
        const double ms = mi + mj, inv = 1 / (rs * ms);
        B.at(b_reff, c) = pi.r * pj.r * ms * inv;
        B.at(b_meff, c) = mi * mj * rs * inv;
      }
      // contact point at the middle of the overlap: arms a_i = -(r_i - d/2) n, a_j = (r_j - d/2) n
      B.at(b_ai, c) = pi.r - 0.5 * delta, B.at(b_aj, c) = pj.r - 0.5 * delta;
      B.at(b_dvx, c) = vi.vx - vj.vx, B.at(b_dvy, c) = vi.vy - vj.vy, B.at(b_dvz, c) = vi.vz - vj.vz;
      B.at(b_wix, c) = vi.wx, B.at(b_wiy, c) = vi.wy, B.at(b_wiz, c) = vi.wz;
      B.at(b_wjx, c) = vj.wx, B.at(b_wjy, c) = vj.wy, B.at(b_wjz, c) = vj.wz;
      B.at(b_dux, c) = ui.vx - uj.vx, B.at(b_duy, c) = ui.vy - uj.vy, B.at(b_duz, c) = ui.vz - uj.vz;
      B.at(b_qix, c) = ui.wx, B.at(b_qiy, c) = ui.wy, B.at(b_qiz, c) = ui.wz;
      B.at(b_qjx, c) = uj.wx, B.at(b_qjy, c) = uj.wy, B.at(b_qjz, c) = uj.wz;
      B.at(b_sx, c) = st.sx, B.at(b_sy, c) = st.sy, B.at(b_sz, c) = st.sz, B.at(b_ut, c) = st.ut;
      B.set_const(c, pair_const_[material_[i] * n_materials_ + material_[j]]);
      tb.i[c] = i, tb.j[c] = j, tb.k[c] = k;
      if (++nb == batch_size) flush();
    }
  }
  flush();
  constexpr int bb = static_cast<int>(PairKind::ball_ball);
  acc.diss[0][bb] += d_nd, acc.diss[1][bb] += d_td, acc.diss[2][bb] += d_sf, acc.diss[3][bb] += d_rf;
  acc.elastic_energy_J += elastic_energy_J;
  acc.contacts_ball_ball += contacts;
  acc.begun[bb] += begun;
  cross_count_[b] = n_cross;
  // the cross shares by target block (a counting sort, stable: each j's shares keep their pair order)
  int* off = cross_begin_[b].data();
  std::fill(off, off + blocks_ + 1, 0);
  const std::uint8_t* blk = block_of_.data();
  for (int x = 0; x < n_cross; ++x) ++off[blk[cross[x].j] + 1];
  for (int r = 0; r < blocks_; ++r) off[r + 1] += off[r];
  std::vector<CrossForce>& sorted = cross_by_target_[b];
  if (sorted.size() < static_cast<std::size_t>(n_cross)) sorted.resize(n_cross);
  int at[max_blocks];
  std::copy(off, off + blocks_, at);
  for (int x = 0; x < n_cross; ++x) sorted[at[blk[cross[x].j]]++] = cross[x];
}

// The shares of the pairs of earlier blocks in the forces of block b's particles, in block and pair order.
void Engine::add_cross_forces(int, int b) {
  FT* F = force_.data();
  std::uint8_t* C = touched_.data();
  for (int q = block_first_source_[b]; q < b; ++q) {
    // a periodic slice's first blocks reach the last ones across the wrap, but not the ones between
    if (!(block_reach_[q] >> b & 1)) continue;
    const CrossForce* e = cross_by_target_[q].data();
    for (int x = cross_begin_[q][b]; x < cross_begin_[q][b + 1]; ++x) {
      FT& f = F[e[x].j];
      f.fx += e[x].fx, f.fy += e[x].fy, f.fz += e[x].fz;
      f.tx += e[x].tx, f.ty += e[x].ty, f.tz += e[x].tz;
      C[e[x].j] = 1;
    }
  }
}


// the instantiations step() dispatches to
template void Engine::pair_forces<HertzMindlinModel, true, true>(int, int, StepAcc&);
template void Engine::pair_forces<HertzMindlinModel, true, false>(int, int, StepAcc&);
template void Engine::pair_forces<HertzMindlinModel, false, true>(int, int, StepAcc&);
template void Engine::pair_forces<HertzMindlinModel, false, false>(int, int, StepAcc&);
template void Engine::pair_forces<LinearSpringDashpot, true, true>(int, int, StepAcc&);
template void Engine::pair_forces<LinearSpringDashpot, true, false>(int, int, StepAcc&);
template void Engine::pair_forces<LinearSpringDashpot, false, true>(int, int, StepAcc&);
template void Engine::pair_forces<LinearSpringDashpot, false, false>(int, int, StepAcc&);

}  // namespace liftopt::dem::kernel
