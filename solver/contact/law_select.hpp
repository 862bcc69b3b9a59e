#pragma once
// Turns the scene's law names into one Engine<ContactLaw<...>> instantiation.
// Adding a law: add its type to the matching variant below and its name to the
// schema's choices; every combination is instantiated by std::visit.
#include <memory>
#include <string>
#include <variant>

#include "integrate/engine.hpp"

namespace dem {

using NormalChoice = std::variant<NormalHertz, NormalThorntonNing>;
using TangentialChoice =
    std::variant<TangentialOff, TangentialMindlinPaper, TangentialMindlinIncremental>;
using RollingChoice = std::variant<RollingOff, RollingConstantTorque, RollingEpsd>;
using BridgeChoice = std::variant<BridgeOff, CapillaryPendular>;

template <class V, std::size_t I = 0>
V choose(const std::string& name) {
  if constexpr (I == std::variant_size_v<V>) {
    throw SceneError("unknown law '" + name + "'");
  } else {
    using T = std::variant_alternative_t<I, V>;
    if (name == T::kName) return V(std::in_place_index<I>);
    return choose<V, I + 1>(name);
  }
}

struct LawChoice {
  std::string normal = "hertz", tangential = "off", rolling = "off", bridge = "off";
};

/// The engine of the scene's law choice. The 36 instantiations are spread over six translation
/// units (solver/contact/engines/, one per normal x tangential law) so that they compile in
/// parallel and no caller compiles them again.
std::unique_ptr<EngineBase> make_engine(const LawChoice& c, const InteractionSpec& pp,
                                        const InteractionSpec& pw, Real skin, Real reach);

/// The engines of one normal x tangential pair, every rolling and bridge law (engines/*.cpp).
template <class N, class T>
std::unique_ptr<EngineBase> make_engine_nt(const LawChoice& c, const InteractionSpec& pp,
                                           const InteractionSpec& pw, Real skin, Real reach);

#define DEM_ENGINES(N, T)                                                                       \
  extern template std::unique_ptr<EngineBase> make_engine_nt<N, T>(                             \
      const LawChoice&, const InteractionSpec&, const InteractionSpec&, Real, Real);
DEM_ENGINES(NormalHertz, TangentialOff)
DEM_ENGINES(NormalHertz, TangentialMindlinPaper)
DEM_ENGINES(NormalHertz, TangentialMindlinIncremental)
DEM_ENGINES(NormalThorntonNing, TangentialOff)
DEM_ENGINES(NormalThorntonNing, TangentialMindlinPaper)
DEM_ENGINES(NormalThorntonNing, TangentialMindlinIncremental)
#undef DEM_ENGINES

}  // namespace dem

namespace dem::size_checks {
// Disabled slots occupy no storage in the per-contact history.
using HertzOnly = ContactLaw<NormalHertz, TangentialOff>;
using HertzMindlin = ContactLaw<NormalHertz, TangentialMindlinPaper>;
static_assert(sizeof(HertzOnly::History) == 1, "an all-Off history must be empty");
static_assert(sizeof(HertzMindlin::History) == sizeof(Vec3), "Off slots must add no bytes");
static_assert(sizeof(ContactLaw<NormalHertz, TangentialMindlinIncremental>::History) == sizeof(Vec3));
static_assert(sizeof(HertzOnly::Params) == sizeof(NormalHertz::Params), "Off params are empty");
static_assert(!HertzOnly::kTorque && HertzMindlin::kTorque, "torque only from a torque law");
static_assert(!HertzMindlin::kReachesBeyondContact, "no reach without a bridge");
}  // namespace dem::size_checks
