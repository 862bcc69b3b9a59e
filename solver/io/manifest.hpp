#pragma once
// The small per-run manifest beside the HDF5 file: what ran, from what, how long, resumed
// or not. JSON, written atomically like the run file.
#include <string>

#include "io/run_record.hpp"

namespace dem {

/// SHA-256 of a byte string, lower-case hex (the digest `sha256sum` prints for a file).
std::string sha256_hex(const std::string& bytes);

/// Path of the manifest of a run file: run.h5 -> run.manifest.json.
std::string manifest_path(const std::string& run_file);

void write_manifest(const RunRecord& run, const std::string& run_file);

}  // namespace dem
