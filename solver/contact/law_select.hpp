#pragma once
// Turns the scene's law names into one Engine<ContactLaw<...>> instantiation.
// Adding a law: add its type to the matching variant below and its name to the
// schema's choices; every combination is instantiated by std::visit.
#include <memory>
#include <string>
#include <variant>

#include "integrate/engine.hpp"

namespace dem {

using NormalChoice = std::variant<NormalHertz>;
using TangentialChoice =
    std::variant<TangentialOff, TangentialMindlinPaper, TangentialMindlinIncremental>;
using RollingChoice = std::variant<RollingOff>;
using BridgeChoice = std::variant<BridgeOff>;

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
