#pragma once
// XDMF sidecar of a run file: every snapshot opens in ParaView (File > Open run.xmf) as
// particles (points with radius, velocity, omega, force, id, broken-bond count), the
// particle-particle contact network (lines with F_n) and the bond network (lines with the
// bond radius and forces), in time order. The data stay in the HDF5 file.
#include <string>

#include "io/run_record.hpp"

namespace dem {

/// run.h5 -> run.xmf
std::string xdmf_path(const std::string& run_file);

void write_xdmf(const RunRecord& run, const std::string& run_file);

}  // namespace dem
