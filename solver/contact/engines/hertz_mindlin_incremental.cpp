// The engines of NormalHertz x TangentialMindlinIncremental, every rolling and bridge law.
#include "contact/engines/make_engine_nt.hpp"

namespace dem {
template std::unique_ptr<EngineBase> make_engine_nt<NormalHertz, TangentialMindlinIncremental>(const LawChoice&, const InteractionSpec&,
                                                                const InteractionSpec&, Real, Real);
}  // namespace dem
