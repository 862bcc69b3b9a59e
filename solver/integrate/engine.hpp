#pragma once
// One force pass + velocity-Verlet step for one composed contact law. Every
// combination of the scene's law choices is its own instantiation of Engine<Law>;
// the run holds it behind EngineBase, so the dispatch is one virtual call per step
// and the pair loop has no flags and no virtual calls.
//
// This file holds EngineBase and the class Engine<Law>: its data members, its nested types
// and constants, the short members, and a declaration of each longer one. Those are defined
// out of class, one part a file, included at the end of this one:
//   engine_step.hpp     prime, step (velocity Verlet), forces, the list rebuild, checkpoint state
//   engine_pairs.hpp    the pair pass (one sweep or two, in lanes or not) and its per-pair helpers
//   engine_gather.hpp   the gather per particle, the deferred gather, the capped moments
//   engine_walls.hpp    the wall pass and the contacts of each wall's candidates
//   engine_bonds.hpp    create_bonds
//   engine_observe.hpp  observe and contacts
//   engine_turn.hpp     the quarter turn of the whole state (the Brazilian test)
// Every part is a header of templates declared inline, as members defined in the class are,
// so each instantiation compiles as if it were all one class body.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <omp.h>

#include "bonds/parallel_bond.hpp"
#include "contact/contact_law.hpp"
#include "contact/lane_laws.hpp"
#include "core/balance.hpp"
#include "core/system.hpp"
#include "geometry/contact_geometry.hpp"
#include "integrate/kick.hpp"
#include "integrate/quarter_turn.hpp"
#include "io/archive.hpp"
#include "neighbors/verlet_list.hpp"

namespace dem {

struct ContactRecord {
  std::int64_t i, j;  // particle ids; j < 0 for a wall: -1 bottom, -2 top, -3 die
  Real fn, ft, overlap;
};

/// Wall time per kernel, accumulated over every step [s].
struct KernelTimes {
  double neighbor = 0, pairs = 0, gather_walls = 0, integrate = 0, bonds = 0;
  double observe = 0;  // observe(): energies and counts for samples, snapshots and stop criteria
  double total() const { return neighbor + pairs + gather_walls + integrate + bonds; }
};

/// No index in both ascending lists (the walls' candidates, built in particle order).
inline bool disjoint(const std::vector<Index>& a, const std::vector<Index>& b) {
  for (std::size_t u = 0, v = 0; u < a.size() && v < b.size();) {
    if (a[u] == b[v]) return false;
    a[u] < b[v] ? ++u : ++v;
  }
  return true;
}

class EngineBase {
 public:
  virtual ~EngineBase() = default;
  /// Forces on every particle for the current positions (start of a stage).
  virtual void prime(System& s, Real dt) = 0;
  /// One velocity-Verlet step.
  virtual void step(System& s, Real dt) = 0;
  /// Energies and counts of the current state. Pure: evaluates the laws on
  /// copies of the histories, so sampling never changes the trajectory.
  virtual Observables observe(const System& s) = 0;
  /// Contacts as of the last observe().
  virtual std::vector<ContactRecord> contacts(const System& s) const = 0;
  /// Inverse masses changed (a stage with another mass scaling).
  virtual void masses_changed(const System& s) = 0;
  virtual bool integrates_rotation() const = 0;
  virtual std::string law_name() const = 0;
  virtual long list_builds() const = 0;
  virtual std::size_t list_pairs() const = 0;
  virtual const KernelTimes& times() const = 0;
  /// Parallel bonds between every pair whose gap is at most spec.gap_tolerance (which must
  /// be below the neighbour skin). Returns the pairs that were within the tolerance; the
  /// bonds made are bonds()->size() (a pair with no contact radius under the reading
  /// "contact" gets none).
  virtual std::size_t create_bonds(System& s, const BondSpec& spec) = 0;
  /// The run's bonds; null until create_bonds (no bond state otherwise).
  virtual const BondSet* bonds() const = 0;
  /// Everything the next steps depend on, for a checkpoint; load() restores it exactly.
  virtual void save(ArchiveOut& a) = 0;
  virtual void load(ArchiveIn& a, const BondSpec& spec) = 0;
  /// The whole state turned a quarter about the x axis through the origin, (x, y, z) ->
  /// (x, -z, y) (integrate/quarter_turn.hpp): particles, pair histories, bonds; the list is built
  /// anew on the turned positions, with the walls as they are (set them first). Exact: four turns
  /// give back the same bits. The walls do not turn with it: their contacts are dropped.
  virtual void turn_quarter_about_x(System& s) = 0;
};

template <class Law>
class Engine final : public EngineBase {
 public:
  using History = typename Law::History;
  using Params = typename Law::Params;

  Engine(Params pp, Params pw, Real skin, Real reach)
      : pp_(pp), pw_(pw), verlet_(skin, Law::kReachesBeyondContact ? reach : 0.0), tight_skin_(kTightSkin * skin) {}

  bool integrates_rotation() const override { return Law::kTorque || bonds_; }

  void save(ArchiveOut& a) override { state(a, BondSpec{}); }
  void load(ArchiveIn& a, const BondSpec& spec) override { state(a, spec); }
  const BondSet* bonds() const override { return bonds_.get(); }

  std::size_t create_bonds(System& s, const BondSpec& spec) override;  // engine_bonds.hpp
  void turn_quarter_about_x(System& s) override;  // engine_turn.hpp
  std::string law_name() const override { return Law::name(); }
  long list_builds() const override { return verlet_.builds(); }
  /// Builds of the tight list (the lane pass of a bridge law) and its pairs now (0: none).
  long tight_builds() const { return tight_builds_; }
  std::size_t tight_pairs() const { return tight_.valid ? tight_.k.size() : 0; }
  std::size_t list_pairs() const override { return list_.size(); }
  void masses_changed(const System& s) override { VerletList::refresh_masses(s.p, list_); }
  const KernelTimes& times() const override { return times_; }
  /// The pair passes' split of the rows between threads (tests fix it: TimedSplit::fix).
  TimedSplit& pair_split() { return pair_split_; }
  /// No particle is a candidate of both punches: their contacts run at the same time.
  bool punches_apart() const { return punches_apart_; }

  void prime(System& s, Real dt) override;  // engine_step.hpp
  void step(System& s, Real dt) override;   // engine_step.hpp

  std::vector<ContactRecord> contacts(const System& s) const override;  // engine_observe.hpp
  Observables observe(const System& s) override;                        // engine_observe.hpp

 private:
  // engine_step.hpp
  template <class A>
  void state(A& a, const BondSpec& spec);
  template <bool kDamp, bool kRot>
  void step_impl(System& s, Real dt);
  [[noreturn]] void report_instability(const System& s, Real dt) const;
  /// moments = false: the moment laws' moments are left to the caller (moments_range)
  void forces(System& s, Real dt, bool moments = true);
  bool walls_moved(const Walls& w) const;
  void rebuild(System& s);
  bool uses_tight() const;
  void rebuild_tight(const System& s);

  // engine_pairs.hpp
  void pair_pass(System& s, Real dt);
  void bridge_lane_pass(System& s, Real dt);
  template <bool kTight>
  void bridge_lane_rows(System& s, Real dt);
  std::size_t row_split(std::size_t k) const { return row_split(k, list_.first_start); }
  static std::size_t row_split(std::size_t k, const std::vector<Index>& first_start);
  [[gnu::always_inline]] bool touching(const Particles& p, std::size_t k) const;
  [[gnu::always_inline]] void apart_pair(const Particles& p, std::size_t k);
  [[gnu::always_inline]] void contact_pair(const Particles& p, std::size_t k, Real dt);

  // engine_gather.hpp
  /// Where the gather finds a particle's pairs: as first end the entries [first_start[i],
  /// first_start[i+1]), pair first_k[e] (first_k null: pair e), as second end the entries
  /// [second_start[i], second_start[i+1]), pair second_k[e]. The list's, or the tight list's.
  struct GatherRows {
    const Index* first_start;
    const Index* first_k;
    const Index* second_start;
    const Index* second_k;
  };
  GatherRows list_rows() const {
    return {list_.first_start.data(), nullptr, list_.second_start.data(), list_.second_pair.data()};
  }
  GatherRows tight_rows() const {
    return {tight_.first_start.data(), tight_.k.data(), tight_.second_start.data(), tight_.second_k.data()};
  }
  void gather(System& s);
  template <bool kSkipIdle = false>
  [[gnu::always_inline]] void gather_one(System& s, std::size_t i) { gather_one<kSkipIdle, false>(s, i, list_rows()); }
  template <bool kSkipIdle, bool kMapped>
  [[gnu::always_inline]] void gather_one(System& s, std::size_t i, const GatherRows& g);
  template <bool kSkipIdle = false, bool kMapped = false>
  void gather_deferred(System& s, std::size_t t, std::size_t nt, const GatherRows& g);
  void apply_moments(System& s, Real dt);
  void moments_range(System& s, Real dt, std::size_t i0, std::size_t i1);

  /// The wall loads of a block of candidates: force components and the touching count.
  struct WallAcc {
    Real axial = 0, radial = 0;
    long n = 0;
  };

  // engine_walls.hpp
  ContactGeometry wall_geometry(const System& s, int w, std::size_t i) const;
  void wall_pass(System& s, Real dt);
  template <int W>
  [[gnu::flatten]] WallAcc wall_block(System& s, std::size_t q0, std::size_t q1, Real dt);

  /// The particles of thread t of nt: its share of the batches of kBatch particles as
  /// schedule(static) would split them (the first nb % nt threads take one batch more). The
  /// kicks, the rolling cap and the walls' owners (wall_pass) use this split.
  static std::pair<std::size_t, std::size_t> thread_particles(std::size_t n, std::size_t nt, std::size_t t) {
    const std::size_t nb = (n + kBatch - 1) / kBatch, per = nb / nt, extra = nb % nt;
    const std::size_t b0 = t * per + std::min(t, extra), b1 = b0 + per + (t < extra ? 1 : 0);
    return {std::min(n, b0 * kBatch), std::min(n, b1 * kBatch)};
  }

  static simd::ParticleArrays arrays(Particles& p) {
    auto d = [](std::vector<Vec3>& a) { return reinterpret_cast<double*>(a.data()); };
    return {d(p.x), d(p.v), d(p.w), d(p.f), d(p.t), p.r.data(), p.inv_m.data(), p.inv_I.data()};
  }

  static std::uint64_t key(std::int64_t a, std::int64_t b) { return pair_key(a, b); }

  template <class T>
  static void permute(std::vector<T>& a, const std::vector<Index>& order) {
    std::vector<T> b(a.size());
    for (std::size_t k = 0; k < order.size(); ++k) b[k] = a[order[k]];
    a.swap(b);
  }

  /// Listed pairs per chunk of the bridge laws' lane pass (as the scalar pass's dynamic chunks).
  static constexpr std::size_t kBridgeChunk = 1024;

  /// Pairs per chunk of the fused pair pass + gather (~100 kB of pair forces and lever arms):
  /// 1,024, 2,048 and 4,096 measured within noise of each other on the dense benchmark.
  static constexpr std::size_t kChunk = 2048;

  static constexpr std::size_t kWallBlocks = 64;
  /// Particles per batch of the kicks' static split between threads.
  static constexpr std::size_t kBatch = 8;
  static constexpr std::size_t kMomentBlock = 512;  // particles: their torques, spins stay in L1
  /// The tight list's skin, a fraction of the list's: 1/2, 1/4, 1/8 and 1/16 measured, 1/4 to
  /// 1/16 alike on the dense benchmark (docs/performance.md, "The tight list").
  static constexpr Real kTightSkin = 0.25;

  Params pp_, pw_;
  KernelTimes times_;
  VerletList verlet_;
  PairList list_;
  bool built_once_ = false;
  Walls walls_build_;
  std::vector<History> hist_;
  std::vector<std::uint8_t> active_;
  std::vector<Vec3> fpair_, arm_, mi_, mj_, roll_;
  std::vector<Real> obs_fn_, obs_ft_, obs_ov_, obs_e_;
  // per wall: histories and contact flags per particle; forces per candidate
  std::vector<History> wall_hist_[Walls::kCount];
  std::vector<std::uint8_t> wall_active_[Walls::kCount];
  std::vector<Index> cand_[Walls::kCount];
  bool punches_apart_ = false;  // no particle is a candidate of both punches (set with cand_)
  std::vector<Vec3> wall_f_[Walls::kCount];
  std::vector<std::uint8_t> wall_touch_[Walls::kCount];  // per candidate: surfaces touch
  std::vector<Real> wall_fn_[Walls::kCount], wall_ft_[Walls::kCount], wall_ov_[Walls::kCount],
      wall_e_[Walls::kCount];
  std::unique_ptr<BondSet> bonds_;  // only in runs with bonds
  struct TouchBuf {  // the arrays of a simd::Touching, kMaxWidth slots of slack
    std::vector<Index> k, i, j;
    std::vector<Real> dx, dy, dz;
    simd::Touching fit(std::size_t n) {
      n += simd::kMaxWidth;
      if (k.size() < n) {
        k.resize(n);
        if constexpr (LaneKernel<Law>::kAvailable || BridgeLaneKernel<Law>::kAvailable) {
          i.resize(n);
          j.resize(n);
          dx.resize(n);
          dy.resize(n);
          dz.resize(n);
        }
      }
      return {k.data(), i.data(), j.data(), dx.data(), dy.data(), dz.data()};
    }
  };
  std::vector<TouchBuf> touching_;  // per thread: the touching pairs of its block
  std::vector<std::vector<Index>> apart_;  // per thread: pairs apart but active (bridge laws in lanes)
  std::vector<std::size_t> acting_;        // per thread: pairs that acted in the last bridge-law lane pass
  bool gathered_ = false;                  // the pair pass gathered the particle forces
  bool sparse_ = false;                    // under a quarter of the listed pairs acted last step
  // sparse_: the particles with a pair that touches or holds a bridge this step (the others'
  // gather is their weight alone); written by the pair pass before they are gathered
  std::vector<std::uint8_t> busy_;
  std::vector<std::vector<Index>> deferred_;  // per thread: particles gathered after the barrier
  TimedSplit pair_split_;  // the pair passes' rows per thread, by their measured times
  int moved_ = -1;  // the last drift's displacement test (1: rebuild), -1 when not made
  /// The tight list (the lane pass of the bridge laws): the listed pairs within tight_skin_ of
  /// touching at its build, or acting then, in the list's order. No other listed pair can
  /// touch (and so act) until some particle has moved tight_skin_/2 from x_build, and a pair
  /// that does not act has zero forces, so the pass sweeps and gathers these alone: the same
  /// bits. Rebuilt from the list (no re-sort) when that happens, and after every list build.
  struct TightList {
    std::vector<Index> k, i, j;  // the list's pair index and ends
    std::vector<Real> rsum;
    std::vector<Index> first_start, second_start, second_k;  // as PairList's, second_k: the list's pair
    std::vector<Vec3> x_build;
    bool valid = false;
  } tight_;
  Real tight_skin_;       // 0: no tight list
  int tight_moved_ = -1;  // the last drift's test against tight_.x_build, -1 when not made
  long tight_builds_ = 0;
};

}  // namespace dem

// The member definitions, one part a file (see the top of this file).
#define DEM_ENGINE_PARTS
#include "integrate/engine_step.hpp"
#include "integrate/engine_pairs.hpp"
#include "integrate/engine_gather.hpp"
#include "integrate/engine_walls.hpp"
#include "integrate/engine_bonds.hpp"
#include "integrate/engine_observe.hpp"
#include "integrate/engine_turn.hpp"
#undef DEM_ENGINE_PARTS
