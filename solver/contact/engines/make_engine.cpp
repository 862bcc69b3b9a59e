// make_engine: the scene's normal x tangential choice to the translation unit that holds its
// engines (make_engine_nt, instantiated in this folder).
#include "contact/law_select.hpp"

namespace dem {

std::unique_ptr<EngineBase> make_engine(const LawChoice& c, const InteractionSpec& pp,
                                        const InteractionSpec& pw, Real skin, Real reach) {
  return std::visit(
      [&](auto n, auto t) -> std::unique_ptr<EngineBase> {
        return make_engine_nt<decltype(n), decltype(t)>(c, pp, pw, skin, reach);
      },
      choose<NormalChoice>(c.normal), choose<TangentialChoice>(c.tangential));
}

}  // namespace dem
