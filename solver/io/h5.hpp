#pragma once
// A thin RAII layer over the HDF5 C API: files, groups, 1-D/2-D datasets, attributes.
#include <hdf5.h>

#include <cstdint>
#include <string>
#include <vector>

#include "core/types.hpp"

namespace dem::h5 {

class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  ~Handle() {
    if (id_ >= 0 && close_) close_(id_);
  }
  hid_t id() const { return id_; }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

Handle create_file(const std::string& path);
Handle open_file(const std::string& path);  // read-only
Handle create_group(hid_t loc, const std::string& name);

void write(hid_t loc, const std::string& name, const std::vector<double>& v);
void write(hid_t loc, const std::string& name, const std::vector<std::int64_t>& v);
void write(hid_t loc, const std::string& name, const std::vector<Vec3>& v);  // N x 3
void write_pairs(hid_t loc, const std::string& name, const std::vector<std::int64_t>& flat);  // M x 2
void attr(hid_t loc, const std::string& name, const std::string& value);
void attr(hid_t loc, const std::string& name, double value);

void write_bytes(hid_t loc, const std::string& name, const std::string& bytes);  // uint8 1-D
std::vector<double> read_doubles(hid_t loc, const std::string& name);
std::string read_bytes(hid_t loc, const std::string& name);
std::string read_string_attr(hid_t loc, const std::string& name);

}  // namespace dem::h5
