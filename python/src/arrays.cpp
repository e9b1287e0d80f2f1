#include "arrays.hpp"

#include <cmath>
#include <cstring>

namespace frdac::python {
namespace {

template <class T>
py::array_t<T> adopt(std::vector<T>&& v, std::vector<py::ssize_t> shape) {
  auto* heap = new std::vector<T>(std::move(v));
  py::capsule owner(heap, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(std::move(shape), heap->data(), owner);
}

std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

DoubleArray as_double(const py::handle& obj, const char* name) {
  if (obj.is_none()) throw py::value_error(std::string(name) + ": None is not an array");
  DoubleArray a = DoubleArray::ensure(obj);
  if (!a) throw py::value_error(std::string(name) + ": not convertible to a float64 array");
  return a;
}

bool is_ndarray(const py::handle& obj) { return py::isinstance<py::array>(obj); }

}  // namespace

std::vector<Vec3> to_points(const py::handle& obj, const char* name, bool allow_empty) {
  DoubleArray a = as_double(obj, name);
  if (a.ndim() != 2 || a.shape(1) != 3)
    throw py::value_error(std::string(name) + ": expected shape (N, 3), got " + shape_text(a));
  const auto n = static_cast<std::size_t>(a.shape(0));
  if (n == 0 && !allow_empty) throw py::value_error(std::string(name) + ": empty (0 points)");
  std::vector<Vec3> out(n);
  const double* d = a.data();
  for (std::size_t i = 0; i < n; ++i) {
    if (!(std::isfinite(d[3 * i]) && std::isfinite(d[3 * i + 1]) && std::isfinite(d[3 * i + 2])))
      throw py::value_error(std::string(name) + ": row " + std::to_string(i) + " is not finite");
  }
  if (n > 0) std::memcpy(static_cast<void*>(out.data()), d, n * sizeof(Vec3));
  return out;
}

Vec3 to_point(const py::handle& obj, const char* name) {
  // Fast path (the per-tick query): a float64 (3,) array is read in place, without a conversion.
  if (is_ndarray(obj)) {
    const auto arr = py::reinterpret_borrow<py::array>(obj);
    if (arr.ndim() == 1 && arr.shape(0) == 3 && arr.itemsize() == sizeof(double) && arr.dtype().kind() == 'f') {
      const auto* base = static_cast<const char*>(arr.data());
      const py::ssize_t st = arr.strides(0);
      Vec3 p;
      for (int k = 0; k < 3; ++k) std::memcpy(&p[k], base + k * st, sizeof(double));
      if (!p.allFinite()) throw py::value_error(std::string(name) + ": not finite");
      return p;
    }
  }
  DoubleArray a = as_double(obj, name);
  if (a.size() != 3 || a.ndim() > 2 || (a.ndim() == 2 && a.shape(0) != 1))
    throw py::value_error(std::string(name) + ": expected shape (3,), got " + shape_text(a));
  const Vec3 p(a.data()[0], a.data()[1], a.data()[2]);
  if (!p.allFinite()) throw py::value_error(std::string(name) + ": not finite");
  return p;
}

Mat3 to_mat3(const py::handle& obj, const char* name) {
  DoubleArray a = as_double(obj, name);
  if (a.ndim() != 2 || a.shape(0) != 3 || a.shape(1) != 3)
    throw py::value_error(std::string(name) + ": expected shape (3, 3), got " + shape_text(a));
  Mat3 m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = a.data()[3 * r + c];
  if (!m.allFinite()) throw py::value_error(std::string(name) + ": not finite");
  return m;
}

std::vector<Tri> to_faces(const py::handle& obj, std::size_t num_vertices, const char* name) {
  if (obj.is_none()) throw py::value_error(std::string(name) + ": None is not an array");
  py::array raw = py::array::ensure(obj);
  if (!raw) throw py::value_error(std::string(name) + ": not an array");
  const char kind = raw.dtype().kind();
  if (kind != 'i' && kind != 'u' && !(raw.size() == 0))
    throw py::value_error(std::string(name) + ": expected an integer array, got dtype kind '" + std::string(1, kind) +
                          "'");
  if (raw.ndim() != 2 || raw.shape(1) != 3)
    throw py::value_error(std::string(name) + ": expected shape (M, 3), got " + shape_text(raw));
  // Range-check in 64 bits before narrowing, so 2**32 + 1 is not read as 1.
  auto a = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(raw);
  const auto m = static_cast<std::size_t>(a.shape(0));
  std::vector<Tri> out(m);
  const std::int64_t* d = a.data();
  const auto nv = static_cast<std::int64_t>(num_vertices);
  for (std::size_t t = 0; t < m; ++t) {
    for (int k = 0; k < 3; ++k) {
      const std::int64_t v = d[3 * t + static_cast<std::size_t>(k)];
      if (v < 0 || v >= nv)
        throw py::value_error(std::string(name) + ": row " + std::to_string(t) + " has index " + std::to_string(v) +
                              " outside [0, " + std::to_string(num_vertices) + ")");
      out[t][k] = static_cast<int>(v);
    }
  }
  return out;
}

std::vector<std::uint8_t> to_labels(const py::handle& obj, std::size_t num_vertices, const char* name) {
  if (obj.is_none()) return {};
  py::array raw = py::array::ensure(obj);
  if (!raw || (raw.dtype().kind() != 'i' && raw.dtype().kind() != 'u'))
    throw py::value_error(std::string(name) + ": expected an integer array");
  auto a = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(raw);
  if (a.ndim() != 1 || static_cast<std::size_t>(a.shape(0)) != num_vertices)
    throw py::value_error(std::string(name) + ": expected shape (" + std::to_string(num_vertices) + ",), got " +
                          shape_text(a));
  std::vector<std::uint8_t> out(num_vertices);
  for (std::size_t i = 0; i < num_vertices; ++i) {
    const std::int64_t v = a.data()[i];
    if (v < 0 || v > 255) throw py::value_error(std::string(name) + ": label outside [0, 255]");
    out[i] = static_cast<std::uint8_t>(v);
  }
  return out;
}

double to_finite(double x, const char* name, bool non_negative) {
  if (!std::isfinite(x)) throw py::value_error(std::string(name) + " must be finite");
  if (non_negative && x < 0.0) throw py::value_error(std::string(name) + " must be >= 0");
  return x;
}

py::array_t<double> from_points(std::vector<Vec3>&& v) {
  static_assert(sizeof(Vec3) == 3 * sizeof(double), "Vec3 must be 3 packed doubles");
  const auto n = static_cast<py::ssize_t>(v.size());
  auto* heap = new std::vector<Vec3>(std::move(v));
  py::capsule owner(heap, [](void* p) { delete static_cast<std::vector<Vec3>*>(p); });
  return py::array_t<double>({n, py::ssize_t{3}}, heap->empty() ? nullptr : heap->front().data(), owner);
}

py::array_t<std::int32_t> from_faces(std::vector<Tri>&& f) {
  static_assert(sizeof(Tri) == 3 * sizeof(std::int32_t), "Tri must be 3 packed int32");
  const auto m = static_cast<py::ssize_t>(f.size());
  auto* heap = new std::vector<Tri>(std::move(f));
  py::capsule owner(heap, [](void* p) { delete static_cast<std::vector<Tri>*>(p); });
  return py::array_t<std::int32_t>({m, py::ssize_t{3}}, heap->empty() ? nullptr : heap->front().data(), owner);
}

py::array_t<std::uint8_t> from_labels(std::vector<std::uint8_t>&& l) {
  const auto n = static_cast<py::ssize_t>(l.size());
  return adopt(std::move(l), {n});
}

py::array_t<double> from_vec3(const Vec3& v) {
  py::array_t<double> a(3);
  std::memcpy(a.mutable_data(), v.data(), 3 * sizeof(double));
  return a;
}

py::array_t<double> from_mat(const Eigen::MatrixXd& m) {
  py::array_t<double> a({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
  auto r = a.mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) r(i, j) = m(i, j);
  return a;
}

}  // namespace frdac::python
