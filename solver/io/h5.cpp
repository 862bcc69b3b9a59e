#include "io/h5.hpp"

#include <stdexcept>

namespace dem::h5 {

namespace {
hid_t check(hid_t id, const std::string& what) {
  if (id < 0) throw std::runtime_error("HDF5: cannot " + what);
  return id;
}
void check(herr_t e, const std::string& what, int) {
  if (e < 0) throw std::runtime_error("HDF5: cannot " + what);
}
}  // namespace

Handle create_file(const std::string& path) {
  return {check(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), "create " + path),
          H5Fclose};
}

Handle open_file(const std::string& path) {
  return {check(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open " + path), H5Fclose};
}

Handle create_group(hid_t loc, const std::string& name) {
  return {check(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                "create group " + name),
          H5Gclose};
}

static void write_raw(hid_t loc, const std::string& name, hid_t type, int rank, const hsize_t* dims,
                      const void* data) {
  Handle space(check(H5Screate_simple(rank, dims, nullptr), "dataspace"), H5Sclose);
  Handle ds(check(H5Dcreate2(loc, name.c_str(), type, space.id(), H5P_DEFAULT, H5P_DEFAULT,
                             H5P_DEFAULT),
                  "create dataset " + name),
            H5Dclose);
  if (dims[0] > 0) check(H5Dwrite(ds.id(), type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write " + name, 0);
}

void write(hid_t loc, const std::string& name, const std::vector<double>& v) {
  const hsize_t d[1] = {v.size()};
  write_raw(loc, name, H5T_NATIVE_DOUBLE, 1, d, v.data());
}

void write(hid_t loc, const std::string& name, const std::vector<std::int64_t>& v) {
  const hsize_t d[1] = {v.size()};
  write_raw(loc, name, H5T_NATIVE_INT64, 1, d, v.data());
}

void write(hid_t loc, const std::string& name, const std::vector<Vec3>& v) {
  std::vector<double> flat(3 * v.size());
  for (std::size_t k = 0; k < v.size(); ++k)
    for (int c = 0; c < 3; ++c) flat[3 * k + c] = v[k][c];
  const hsize_t d[2] = {v.size(), 3};
  write_raw(loc, name, H5T_NATIVE_DOUBLE, 2, d, flat.data());
}

void write_pairs(hid_t loc, const std::string& name, const std::vector<std::int64_t>& flat) {
  const hsize_t d[2] = {flat.size() / 2, 2};
  write_raw(loc, name, H5T_NATIVE_INT64, 2, d, flat.data());
}

void attr(hid_t loc, const std::string& name, const std::string& value) {
  Handle type(check(H5Tcopy(H5T_C_S1), "string type"), H5Tclose);
  check(H5Tset_size(type.id(), value.empty() ? 1 : value.size()), "string size", 0);
  check(H5Tset_cset(type.id(), H5T_CSET_UTF8), "string cset", 0);
  Handle space(check(H5Screate(H5S_SCALAR), "scalar space"), H5Sclose);
  Handle a(check(H5Acreate2(loc, name.c_str(), type.id(), space.id(), H5P_DEFAULT, H5P_DEFAULT),
                 "create attribute " + name),
           H5Aclose);
  const std::string v = value.empty() ? std::string(1, '\0') : value;
  check(H5Awrite(a.id(), type.id(), v.data()), "write attribute " + name, 0);
}

void attr(hid_t loc, const std::string& name, double value) {
  Handle space(check(H5Screate(H5S_SCALAR), "scalar space"), H5Sclose);
  Handle a(check(H5Acreate2(loc, name.c_str(), H5T_NATIVE_DOUBLE, space.id(), H5P_DEFAULT,
                            H5P_DEFAULT),
                 "create attribute " + name),
           H5Aclose);
  check(H5Awrite(a.id(), H5T_NATIVE_DOUBLE, &value), "write attribute " + name, 0);
}

void write_bytes(hid_t loc, const std::string& name, const std::string& bytes) {
  const hsize_t d[1] = {bytes.size()};
  write_raw(loc, name, H5T_NATIVE_UINT8, 1, d, bytes.data());
}

std::string read_bytes(hid_t loc, const std::string& name) {
  Handle ds(check(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), "open dataset " + name), H5Dclose);
  Handle space(check(H5Dget_space(ds.id()), "dataspace"), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(space.id());
  std::string v(static_cast<std::size_t>(n), '\0');
  if (n > 0)
    check(H5Dread(ds.id(), H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()),
          "read " + name, 0);
  return v;
}

std::vector<double> read_doubles(hid_t loc, const std::string& name) {
  Handle ds(check(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), "open dataset " + name), H5Dclose);
  Handle space(check(H5Dget_space(ds.id()), "dataspace"), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(space.id());
  std::vector<double> v(static_cast<std::size_t>(n));
  if (n > 0)
    check(H5Dread(ds.id(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()),
          "read " + name, 0);
  return v;
}

std::string read_string_attr(hid_t loc, const std::string& name) {
  Handle a(check(H5Aopen(loc, name.c_str(), H5P_DEFAULT), "open attribute " + name), H5Aclose);
  Handle type(check(H5Aget_type(a.id()), "attribute type"), H5Tclose);
  const std::size_t size = H5Tget_size(type.id());
  std::string s(size, '\0');
  check(H5Aread(a.id(), type.id(), s.data()), "read attribute " + name, 0);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

}  // namespace dem::h5
