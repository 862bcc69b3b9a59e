#pragma once
// The definition of make_engine_nt<N, T>: every rolling x bridge law of one normal x tangential
// pair, instantiated by one file of this folder each.
#include "contact/law_select.hpp"

namespace dem {

template <class N, class T>
std::unique_ptr<EngineBase> make_engine_nt(const LawChoice& c, const InteractionSpec& pp,
                                           const InteractionSpec& pw, Real skin, Real reach) {
  return std::visit(
      [&](auto r, auto b) -> std::unique_ptr<EngineBase> {
        using Law = ContactLaw<N, T, decltype(r), decltype(b)>;
        return std::make_unique<Engine<Law>>(Law::make(pp), Law::make(pw), skin, reach);
      },
      choose<RollingChoice>(c.rolling), choose<BridgeChoice>(c.bridge));
}

}  // namespace dem
