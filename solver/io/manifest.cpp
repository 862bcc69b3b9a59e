#include "io/manifest.hpp"

#include <openssl/evp.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace dem {

std::string sha256_hex(const std::string& bytes) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), md, &len, EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("SHA-256 failed");
  std::string out;
  for (unsigned int k = 0; k < len; ++k) out += fmt::format("{:02x}", md[k]);
  return out;
}

std::string manifest_path(const std::string& run_file) {
  std::filesystem::path p(run_file);
  if (p.extension() == ".h5") p.replace_extension();
  return p.string() + ".manifest.json";
}

void write_manifest(const RunRecord& run, const std::string& run_file) {
  namespace fs = std::filesystem;
  auto str = [&](const char* k) {
    auto it = run.str_attrs.find(k);
    return it == run.str_attrs.end() ? std::string() : it->second;
  };
  auto num = [&](const char* k) {
    auto it = run.num_attrs.find(k);
    return it == run.num_attrs.end() ? 0.0 : it->second;
  };
  std::ifstream in(run_file, std::ios::binary);
  std::stringstream data;
  data << in.rdbuf();
  nlohmann::ordered_json j;
  j["run_file"] = fs::path(run_file).filename().string();
  j["run_file_sha256"] = sha256_hex(data.str());
  j["scene_file"] = str("scene_file");
  j["scene_sha256"] = sha256_hex(str("scene"));
  j["solver_version"] = str("solver_version");
  j["git_revision"] = str("git_revision");
  j["compiler"] = str("compiler");
  j["compile_flags"] = str("compile_flags");
  j["contact_law"] = str("contact_law");
  j["threads"] = int(num("threads"));
  j["seed"] = static_cast<long long>(num("seed"));
  j["particles"] = static_cast<long long>(num("particles"));
  j["started"] = str("started");
  j["finished"] = str("finished");
  j["wall_time_s"] = num("wall_time_s");
  // both include the earlier processes of a resumed run and the runs whose states it continues
  j["cpu_time_s"] = num("cpu_time_s");
  if (!str("started_from_state").empty()) {
    j["started_from_state"] = str("started_from_state");
    j["stages_inherited"] = static_cast<long long>(num("stages_inherited"));
    // a state saved open (--save-state-open): the steps of the stage it continued it had taken
    if (num("stage_steps_inherited") > 0)
      j["stage_steps_inherited"] = static_cast<long long>(num("stage_steps_inherited"));
  }
  j["resumed"] = static_cast<long long>(num("resumed"));
  if (num("resumed") > 0) {
    j["resumed_from"] = str("resumed_from");
    j["resumed_stage"] = str("resumed_stage");
    j["resumed_at_step"] = static_cast<long long>(num("resumed_at_step"));
  }
  j["stages"] = nlohmann::ordered_json::array();
  for (const auto& st : run.stages) {
    nlohmann::ordered_json s;
    s["name"] = st.name;
    s["type"] = st.type;
    auto n = [&](const char* k) {
      auto it = st.num_attrs.find(k);
      return it == st.num_attrs.end() ? 0.0 : it->second;
    };
    s["steps"] = static_cast<long long>(n("steps"));
    s["wall_time_s"] = n("wall_time_s");
    // where the stage's wall time went (solver/stages: kStageTimeNames, and the rest)
    nlohmann::ordered_json k = nlohmann::ordered_json::object();
    for (const auto& [key, value] : st.num_attrs)
      if (key.rfind("time_", 0) == 0 && key.size() > 7 && key.substr(key.size() - 2) == "_s")
        k[key.substr(5, key.size() - 7)] = value;
    if (!k.empty()) s["kernel_times_s"] = k;
    auto it = st.str_attrs.find("stop_reason");
    s["stop_reason"] = it == st.str_attrs.end() ? "" : it->second;
    j["stages"].push_back(s);
  }
  const fs::path target(manifest_path(run_file));
  const fs::path tmp = target.parent_path() /
                       fmt::format(".{}.tmp-{}", target.filename().string(), static_cast<long>(getpid()));
  {
    std::ofstream out(tmp);
    out << j.dump(2) << "\n";
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, target);
}

}  // namespace dem
