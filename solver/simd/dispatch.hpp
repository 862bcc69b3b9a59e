#pragma once
// The lane kernels and the SIMD target they run on, chosen at run time.
//
// One portable build holds every lane kernel compiled for each x86-64 target Google Highway
// offers (AVX-512, AVX2, SSE4; simd/kernels.cpp); the widest one the CPU supports runs, unless
// DEM_SIMD or `dem run --simd` names another. "scalar" runs no lane kernel: the engine's scalar
// loops alone. Every lane performs exactly the scalar law's IEEE operations in its order (no
// FMA contraction: -ffp-contract=off; sqrt and division are correctly rounded; branches become
// selects), so every target gives the same bits — tests/cpp/test_lanes.cpp and test_kick.cpp
// check each kernel on every target the machine has, tests/python/test_simd_targets.py whole runs.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/types.hpp"

namespace dem::simd {

enum class Target { kScalar, kSse4, kAvx2, kAvx512 };

/// "scalar", "sse4", "avx2", "avx512".
const char* name(Target t);
/// The targets this CPU can run, widest first; "scalar" always last.
std::vector<Target> supported();
/// The target the kernels run on now.
Target active();
/// Runs t from now on (every thread). Throws std::invalid_argument when the CPU lacks it.
void force(Target t);
/// "auto" (the widest), or a name of name(); the error names the value and what is allowed.
void force(const std::string& name);
/// Doubles per register of the active target (1 for scalar).
std::size_t width();
/// Whether a lane kernel runs (the active target is not "scalar").
inline bool lanes() { return active() != Target::kScalar; }

/// dem::cbrt (core/cbrt.hpp) of x[0, n) to out, a register at a time on the active target: the
/// lane form the Thornton-Ning kernel takes, for the tests to compare with the scalar one.
void cbrt_lanes(const double* x, double* out, std::size_t n);

/// The most pairs a kernel writes past the last touching one (TouchBuf's slack).
inline constexpr int kMaxWidth = 8;

/// The touching pairs the first sweep found, with what the contact sweep reuses of them: the
/// pair, its two particles and d = x_j - x_i. Each array has kMaxWidth slots of slack at its end.
struct Touching {
  Index* k;
  Index* i;
  Index* j;
  double* dx;
  double* dy;
  double* dz;
};

/// Hertz + Mindlin (paper form) parameters of one interaction, as the lane kernels read them.
struct HertzMindlinParams {
  double e_star, beta, mu, g_star;
};

/// The particle arrays the kernels read and write (Vec3 arrays as 3 doubles each).
struct ParticleArrays {
  double* x;
  double* v;
  double* w;
  double* f;
  double* t;
  const double* r;
  const double* inv_m;
  const double* inv_I;
};

/// The pair list arrays the kernels read.
struct PairArrays {
  const Index* i;
  const Index* j;
  const double* rsum;
  const double* m_star;
};

/// The per-pair state of Hertz + Mindlin: the history xi (3 doubles a pair), the pair force on
/// i, its lever arm n x F_t, and the contact flag.
struct PairState {
  double* xi;
  double* f;
  double* arm;
  std::uint8_t* active;
};

/// The first sweep over the listed pairs [k0, k1): appends the touching ones (|x_j - x_i|^2 <
/// (R_i + R_j)^2) to out from slot n_touch on and returns the new count; a pair apart but in
/// contact before gets its history, force, lever arm and flag reset (a pair out of contact
/// before has them zero already).
std::size_t sweep(std::size_t k0, std::size_t k1, const double* x, const PairArrays& list,
                  const PairState& st, const Touching& out, std::size_t n_touch);

/// Hertz + Mindlin on the touching pairs t[q0, q1) in full batches of the target's width;
/// returns where it stopped (the rest, fewer than a batch, is the caller's).
std::size_t hertz_mindlin_pairs(const Touching& t, std::size_t q0, std::size_t q1,
                                const ParticleArrays& p, const PairArrays& list,
                                const HertzMindlinParams& pp, const PairState& st, double dt);

/// The die's candidates cand[q0, q1) (distinct particles) in full batches: contact with the
/// inner surface of the cylinder of radius rc, force and torque added to the particles, their
/// history and flag set (reset when apart), wall_f[q] and wall_touch[q] written; the load terms
/// added to axial, radial and n in candidate order. Returns where it stopped.
struct WallLoadSums {
  double axial = 0, radial = 0;
  long n = 0;
};
std::size_t hertz_mindlin_die(const Index* cand, std::size_t q0, std::size_t q1, double rc,
                              const ParticleArrays& p, const HertzMindlinParams& pw, double* xi,
                              std::uint8_t* act, double* wall_f, std::uint8_t* wall_touch,
                              WallLoadSums& acc, double dt);

/// The rolling slot of a law the paper kernels run: none, RollingConstantTorque in its spring
/// form (a spring per side, PaperLayout mi and mj) or RollingEpsd (one moment, PaperLayout mi).
enum class PaperRolling { kOff, kSpring, kEpsd };

/// The normal slot of a law the paper kernels run: NormalThorntonNing (its history: PaperLayout
/// delta_max, f_max, r_p, delta_p) or NormalHertz (no history; its dashpot reads m* per pair,
/// PaperState::m_star, and 1 / inv_m at the die).
enum class PaperNormal { kThorntonNing, kHertz };

/// The tangential slot: TangentialMindlinPaper (history: the displacement xi) or
/// TangentialMindlinIncremental (history: the force F_t); either at PaperLayout::xi.
enum class PaperTangential { kPaper, kIncremental };

/// The paper's law between particles (Thornton-Ning, Mindlin in the paper's form, constant-torque
/// rolling with its spring, pendular bridge) as the lane kernels read it; the same law with
/// another rolling slot (EPSD or none), without the bridge, or with the Hertz normal.
struct PaperParams {
  double e_star, p_y, c_y, k_fy;        // NormalThorntonNing (e_star: NormalHertz's too)
  double mu, g_star;                    // TangentialMindlinPaper
  double mu_r, kappa;                   // the rolling law (spring or EPSD)
  double gamma_cos, theta, phi, s_min;  // CapillaryPendular, particle-particle
  PaperRolling rolling = PaperRolling::kSpring;
  bool bridge = true;  // false: no bridge slot (PaperLayout volume, s_rup = -1), nothing pulls
  PaperNormal normal = PaperNormal::kThorntonNing;
  double beta = 0;  // NormalHertz's damping factor
  PaperTangential tangential = PaperTangential::kPaper;
};

/// Where the fields of a pair's history lie, in doubles from the pair's start; stride doubles
/// a pair. The engine takes them from the law's History, so the kernels need not know it.
/// Without rolling (PaperParams::rolling) mi = mj = -1 and PaperState's mi and mj and paper_die's
/// roll are neither read nor written; with EPSD mi is its one moment and mj = -1. With the Hertz
/// normal delta_max = f_max = r_p = delta_p = -1. xi is the tangential slot's vector (xi or F_t).
struct PaperLayout {
  std::ptrdiff_t stride, delta_max, f_max, r_p, delta_p, xi, mi, mj, volume, s_rup;
};

/// The per-pair state of the paper's law: the histories, the pair force on i, its lever arm,
/// the rolling moments on i and j, and the contact flag; m_star, the pair list's effective
/// masses, read by the Hertz normal only.
struct PaperState {
  double* hist;
  double* f;
  double* arm;
  double* mi;
  double* mj;
  std::uint8_t* active;
  const double* m_star = nullptr;
};

/// The first sweep of a law with bridges over the listed pairs [k0, k1): appends the touching
/// ones to out from slot n_touch on (returns the new count) and those apart but active (a bridge
/// may hold them) to apart from slot n_apart on; it changes no state. With kmap, list is a
/// subset of the pair list (the tight list): entry k is the list's pair kmap[k], whose index
/// goes to out.k and apart and whose flag is active[kmap[k]].
std::size_t sweep_bridged(std::size_t k0, std::size_t k1, const double* x, const PairArrays& list,
                          const std::uint8_t* active, const Touching& out, std::size_t n_touch, Index* apart,
                          std::size_t& n_apart, const Index* kmap = nullptr);

/// The paper's law on the touching pairs t[q0, q1) in full batches of the target's width;
/// returns where it stopped (the rest, fewer than a batch, is the caller's). A bridge forms on
/// a pair that touches without one, as in CapillaryPendular::eval.
std::size_t paper_pairs(const Touching& t, std::size_t q0, std::size_t q1, const ParticleArrays& p,
                        const PaperParams& pp, const PaperLayout& layout, const PaperState& st, double dt);

/// The paper's law on the pairs apart[q0, q1) that sweep_bridged found apart but active, in full
/// batches (the rest is the caller's): a held bridge pulls until its rupture gap and the
/// contact's histories are cleared (ContactLaw::eval_separated); a pair without one is reset.
std::size_t paper_apart(const Index* apart, std::size_t q0, std::size_t q1, const ParticleArrays& p,
                        const PairArrays& list, const PaperParams& pp, const PaperLayout& layout,
                        const PaperState& st);

/// The paper's law against the die (pw: the wall's parameters; the bridge in its wall form, exact
/// or short) for the candidates cand[q0, q1) in full batches, as hertz_mindlin_die does for
/// Hertz + Mindlin: forces, torques and the rolling moments (roll, 3 doubles a particle) added
/// to the particles, histories and flags set, wall_f and wall_touch written, the loads summed.
std::size_t paper_die(const Index* cand, std::size_t q0, std::size_t q1, double rc, const ParticleArrays& p,
                      const PaperParams& pw, bool exact_wall, const PaperLayout& layout, double* hist,
                      std::uint8_t* act, double* roll, double* wall_f, std::uint8_t* wall_touch, WallLoadSums& acc,
                      double dt);

/// The first half kick and drift of velocity Verlet for the particles [i0, i1), with Cundall's
/// local damping alpha when damp, the rotation when rot: v += h/m F, x += dt v, w += h/I T.
/// With x_build (3 doubles a particle, the list's positions at its last build), true when a
/// particle's new position is more than sqrt(lim2) from it: VerletList::needs_rebuild's test,
/// made while the positions are in registers (false without x_build). With x_build, x_tight
/// (the tight list's positions at its build) and moved_tight, *moved_tight says the same of
/// x_tight and lim2t.
bool kick_first(const ParticleArrays& p, std::size_t i0, std::size_t i1, double h, double dt,
                double alpha, bool damp, bool rot, const double* x_build = nullptr, double lim2 = 0,
                const double* x_tight = nullptr, double lim2t = 0, bool* moved_tight = nullptr);
/// The second half kick; true when a particle moves more than 0.2 of its radius in a step.
/// With moments (and rot): first t += those rolling moments (3 doubles a particle), capped at
/// I |w| / dt where capped (add_capped_moments), then the kick from the new t in registers.
bool kick_second(const ParticleArrays& p, std::size_t i0, std::size_t i1, double h, double dt,
                 double alpha, bool damp, bool rot, const double* moments = nullptr, bool capped = false);

/// t += the rolling moment m capped per particle at I |w| / dt (antiparallel to w), for the
/// particles [i0, i1): RollingConstantTorque::limit in lanes.
void add_capped_moments(const double* m, const double* w, const double* inv_I, double* t,
                        std::size_t i0, std::size_t i1, double dt);

}  // namespace dem::simd
