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

inline std::unique_ptr<EngineBase> make_engine(const LawChoice& c, const InteractionSpec& pp,
                                               const InteractionSpec& pw, Real skin, Real reach) {
  return std::visit(
      [&](auto n, auto t, auto r, auto b) -> std::unique_ptr<EngineBase> {
        using Law = ContactLaw<decltype(n), decltype(t), decltype(r), decltype(b)>;
        return std::make_unique<Engine<Law>>(Law::make(pp), Law::make(pw), skin, reach);
      },
      choose<NormalChoice>(c.normal), choose<TangentialChoice>(c.tangential),
      choose<RollingChoice>(c.rolling), choose<BridgeChoice>(c.bridge));
}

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
