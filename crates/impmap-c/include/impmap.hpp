// impmap.hpp: a header-only C++17 wrapper of impmap.h.
//
// - RAII handles: impmap::Model, impmap::Gains, impmap::Controller (movable, not copyable).
// - Arguments are views (impmap::In, impmap::Out: a pointer and a size), built implicitly from
//   std::array, std::vector or (pointer, size); an empty view is the C interface's NULL
//   ("skip this output", "zero velocity"). Sizes are checked against the model.
// - The calls that build things (Model::from_urdf, Gains, Controller) throw a typed
//   impmap::Error subclass carrying the status and the library's message. The real-time calls
//   (kinematics, map_to_joint, reset, update, set_gains) are noexcept and return the status,
//   as the C interface does: nothing in them allocates or throws.
//
// Conventions, units and the real-time rules are those of impmap.h.
#ifndef IMPMAP_HPP
#define IMPMAP_HPP

#include "impmap.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace impmap {

/// The error of a call that builds something: its status and the library's message.
class Error : public std::runtime_error {
 public:
  Error(impmap_status status, const std::string& message)
      : std::runtime_error(message), status_(status) {}
  /// The status the C call returned.
  impmap_status status() const noexcept { return status_; }

 private:
  impmap_status status_;
};

/// A required pointer was NULL.
struct NullArgError : Error { using Error::Error; };
/// A size did not match the model.
struct DimensionError : Error { using Error::Error; };
/// An input held a NaN or an infinity.
struct NonFiniteError : Error { using Error::Error; };
/// A value was outside its valid range.
struct OutOfRangeError : Error { using Error::Error; };
/// A URDF or TOML text could not be read, or names something that does not exist.
struct ParseError : Error { using Error::Error; };
/// A singular configuration.
struct SingularError : Error { using Error::Error; };
/// A gain matrix that is not symmetric positive (semi-)definite.
struct GainError : Error { using Error::Error; };
/// A defect inside the library.
struct InternalError : Error { using Error::Error; };

/// Throws the typed error of a status that is not IMPMAP_OK, with `message` (or the status's
/// own sentence when `message` is empty). Call it after the C call has written its message:
/// `throw_if(impmap_x(..., e.text, ...), e.text)` would read the buffer before the call.
inline void throw_if(impmap_status s, const std::string& message = std::string()) {
  if (s == IMPMAP_OK) return;
  const std::string m = message.empty() ? std::string(impmap_status_message(s)) : message;
  switch (s) {
    case IMPMAP_NULL_ARG: throw NullArgError(s, m);
    case IMPMAP_DIMENSION: throw DimensionError(s, m);
    case IMPMAP_NON_FINITE: throw NonFiniteError(s, m);
    case IMPMAP_OUT_OF_RANGE: throw OutOfRangeError(s, m);
    case IMPMAP_PARSE: throw ParseError(s, m);
    case IMPMAP_SINGULAR: throw SingularError(s, m);
    case IMPMAP_GAIN: throw GainError(s, m);
    default: throw InternalError(s, m);
  }
}

/// A read-only view of doubles: empty means "not given" (NULL).
class In {
 public:
  constexpr In() noexcept = default;
  constexpr In(const double* data, std::size_t size) noexcept : data_(data), size_(size) {}
  template <std::size_t K>
  constexpr In(const std::array<double, K>& a) noexcept : data_(a.data()), size_(K) {}
  In(const std::vector<double>& v) noexcept : data_(v.data()), size_(v.size()) {}
  constexpr const double* data() const noexcept { return size_ ? data_ : nullptr; }
  constexpr std::size_t size() const noexcept { return size_; }

 private:
  const double* data_ = nullptr;
  std::size_t size_ = 0;
};

/// A writable view of doubles: empty means "skip this output" (NULL).
class Out {
 public:
  constexpr Out() noexcept = default;
  constexpr Out(double* data, std::size_t size) noexcept : data_(data), size_(size) {}
  template <std::size_t K>
  constexpr Out(std::array<double, K>& a) noexcept : data_(a.data()), size_(K) {}
  Out(std::vector<double>& v) noexcept : data_(v.data()), size_(v.size()) {}
  constexpr double* data() const noexcept { return size_ ? data_ : nullptr; }
  constexpr std::size_t size() const noexcept { return size_; }

 private:
  double* data_ = nullptr;
  std::size_t size_ = 0;
};

/// The task a model controls.
enum class Task : impmap_task {
  Pose = IMPMAP_TASK_POSE,          ///< position and orientation, M = 6
  Position = IMPMAP_TASK_POSITION,  ///< the tip origin's position, M = 3
  Planar = IMPMAP_TASK_PLANAR,      ///< the planar arm's (x, y), M = 2
};

/// A mapping method.
enum class Method : impmap_method {
  Smm = IMPMAP_SMM,
  Cct = IMPMAP_CCT,
  Ldmm = IMPMAP_LDMM,
};

namespace detail {
/// A message buffer for the building calls.
struct ErrBuf {
  char text[1024] = {0};
};
inline bool fits(std::size_t got, std::size_t want) noexcept { return got == want; }
inline bool fits_or_empty(std::size_t got, std::size_t want) noexcept { return got == 0 || got == want; }
}  // namespace detail

/// A robot and its task (impmap_model): immutable, shareable by threads.
class Model {
 public:
  /// The chain from `base` (empty: the root link) to `tip` of a URDF document held in a string,
  /// with joints held at values, for a pose or position task. Throws ParseError,
  /// OutOfRangeError, NonFiniteError.
  static Model from_urdf(const std::string& urdf_xml, const std::string& tip, Task task = Task::Pose,
                         const std::string& base = std::string(),
                         const std::vector<std::pair<std::string, double>>& locked = {}) {
    std::vector<const char*> names;
    std::vector<double> values;
    for (const auto& l : locked) {
      names.push_back(l.first.c_str());
      values.push_back(l.second);
    }
    detail::ErrBuf e;
    impmap_model* m = nullptr;
    const impmap_status s = impmap_model_from_urdf(
        urdf_xml.c_str(), base.empty() ? nullptr : base.c_str(), tip.c_str(), names.empty() ? nullptr : names.data(),
        values.empty() ? nullptr : values.data(), locked.size(), static_cast<impmap_task>(task), &m, e.text,
        sizeof e.text);
    throw_if(s, e.text);
    return Model(m);
  }

  /// The FUM SCARA's planar 2R arm (l1 = 0.4 m, l2 = 0.3 m).
  static Model fum_scara() {
    detail::ErrBuf e;
    impmap_model* m = nullptr;
    const impmap_status s = impmap_model_fum_scara(&m, e.text, sizeof e.text);
    throw_if(s, e.text);
    return Model(m);
  }

  /// A planar 2R arm with link lengths l1, l2 [m].
  static Model planar(double l1, double l2) {
    detail::ErrBuf e;
    impmap_model* m = nullptr;
    const double l[2] = {l1, l2};
    const impmap_status s = impmap_model_planar(l, 2, &m, e.text, sizeof e.text);
    throw_if(s, e.text);
    return Model(m);
  }

  Model(Model&& o) noexcept : m_(std::exchange(o.m_, nullptr)) {}
  Model& operator=(Model&& o) noexcept {
    if (this != &o) {
      impmap_model_free(m_);
      m_ = std::exchange(o.m_, nullptr);
    }
    return *this;
  }
  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;
  ~Model() { impmap_model_free(m_); }

  /// Joint count N.
  std::size_t dof() const noexcept { return impmap_model_dof(m_); }
  /// Task dimension M.
  std::size_t task_dim() const noexcept { return impmap_model_task_dim(m_); }
  /// Name of moving joint i (base to tip), or nullptr.
  const char* joint_name(std::size_t i) const noexcept { return impmap_model_joint_name(m_, i); }
  /// The C handle.
  const impmap_model* get() const noexcept { return m_; }

  /// impmap_kinematics with sizes checked: q (N), qd (N or empty), wrench (M or empty); outputs
  /// p (3), R (9), J and J_dot (M*N), K_g (N*N), each of that size or empty. Real-time.
  impmap_status kinematics(In q, In qd, In wrench, Out p, Out R, Out J = Out(), Out J_dot = Out(),
                           Out K_g = Out()) const noexcept {
    const std::size_t n = dof(), m = task_dim();
    if (!detail::fits(q.size(), n) || !detail::fits_or_empty(qd.size(), n) || !detail::fits_or_empty(wrench.size(), m) ||
        !detail::fits_or_empty(p.size(), 3) || !detail::fits_or_empty(R.size(), 9) ||
        !detail::fits_or_empty(J.size(), m * n) || !detail::fits_or_empty(J_dot.size(), m * n) ||
        !detail::fits_or_empty(K_g.size(), n * n))
      return IMPMAP_DIMENSION;
    return impmap_kinematics(m_, q.data(), qd.data(), wrench.data(), p.data(), R.data(), J.data(), J_dot.data(),
                             K_g.data());
  }

  /// impmap_map_to_joint with sizes checked: Mx, Dx, Kx (M*M); Mn, Dn, Kn (N*N, or all empty);
  /// M_theta, D_theta (N*N), K_theta (N*N, or N*M for LDMM), each that size or empty. Real-time.
  impmap_status map_to_joint(Method method, In q, In qd, In wrench, In Mx, In Dx, In Kx, In Mn, In Dn, In Kn,
                             Out M_theta, Out D_theta, Out K_theta) const noexcept {
    const std::size_t n = dof(), m = task_dim();
    const std::size_t k = method == Method::Ldmm ? n * m : n * n;
    if (!detail::fits(q.size(), n) || !detail::fits_or_empty(qd.size(), n) || !detail::fits_or_empty(wrench.size(), m) ||
        !detail::fits(Mx.size(), m * m) || !detail::fits(Dx.size(), m * m) || !detail::fits(Kx.size(), m * m) ||
        !detail::fits_or_empty(Mn.size(), n * n) || !detail::fits_or_empty(Dn.size(), n * n) ||
        !detail::fits_or_empty(Kn.size(), n * n) || !detail::fits_or_empty(M_theta.size(), n * n) ||
        !detail::fits_or_empty(D_theta.size(), n * n) || !detail::fits_or_empty(K_theta.size(), k))
      return IMPMAP_DIMENSION;
    return impmap_map_to_joint(m_, static_cast<impmap_method>(method), q.data(), qd.data(), wrench.data(), Mx.data(),
                               Dx.data(), Kx.data(), Mn.data(), Dn.data(), Kn.data(), M_theta.data(), D_theta.data(),
                               K_theta.data());
  }

 private:
  explicit Model(impmap_model* m) noexcept : m_(m) {}
  impmap_model* m_ = nullptr;
};

/// Validated Cartesian gains (impmap_gains) of an m-dimensional task; build before the loop.
class Gains {
 public:
  /// Mx, Dx, Kx: m*m values each, column-major. Throws GainError, DimensionError.
  Gains(std::size_t m, In Mx, In Dx, In Kx) {
    if (!detail::fits(Mx.size(), m * m) || !detail::fits(Dx.size(), m * m) || !detail::fits(Kx.size(), m * m))
      throw DimensionError(IMPMAP_DIMENSION, "Gains: Mx, Dx and Kx need m*m values each");
    detail::ErrBuf e;
    const impmap_status s = impmap_gains_new(m, Mx.data(), Dx.data(), Kx.data(), &g_, e.text, sizeof e.text);
    throw_if(s, e.text);
  }
  Gains(Gains&& o) noexcept : g_(std::exchange(o.g_, nullptr)) {}
  Gains& operator=(Gains&& o) noexcept {
    if (this != &o) {
      impmap_gains_free(g_);
      g_ = std::exchange(o.g_, nullptr);
    }
    return *this;
  }
  Gains(const Gains&) = delete;
  Gains& operator=(const Gains&) = delete;
  ~Gains() { impmap_gains_free(g_); }
  /// The C handle.
  const impmap_gains* get() const noexcept { return g_; }

 private:
  impmap_gains* g_ = nullptr;
};

/// One control thread's admittance controller (impmap_controller).
class Controller {
 public:
  using Input = impmap_controller_input;
  using Output = impmap_controller_output;

  /// A controller of `model` running `method`, configured by the [controller], [gains],
  /// [nullspace] and [equilibrium] tables of `config_toml`. Throws ParseError, GainError,
  /// DimensionError, OutOfRangeError, NonFiniteError, SingularError.
  Controller(const Model& model, const std::string& config_toml, Method method) {
    detail::ErrBuf e;
    const impmap_status s = impmap_controller_new(model.get(), config_toml.c_str(), static_cast<impmap_method>(method),
                                                  &c_, e.text, sizeof e.text);
    throw_if(s, e.text);
  }
  Controller(Controller&& o) noexcept : c_(std::exchange(o.c_, nullptr)) {}
  Controller& operator=(Controller&& o) noexcept {
    if (this != &o) {
      impmap_controller_free(c_);
      c_ = std::exchange(o.c_, nullptr);
    }
    return *this;
  }
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;
  ~Controller() { impmap_controller_free(c_); }

  /// Joint count N.
  std::size_t dof() const noexcept { return impmap_controller_dof(c_); }

  /// Back at rest at the equilibrium, checked against the measured state q (N), qd (N or
  /// empty); `out`, when given, receives the rest output. Real-time.
  impmap_status reset(In q, In qd = In(), Output* out = nullptr) noexcept {
    if (!detail::fits_or_empty(qd.size(), q.size())) return IMPMAP_DIMENSION;
    return impmap_controller_reset(c_, q.data(), qd.data(), q.size(), out);
  }

  /// One control cycle. Real-time.
  impmap_status update(const Input& input, Output& output) noexcept {
    return impmap_controller_update(c_, &input, &output);
  }

  /// Blends toward validated gains. Real-time.
  impmap_status set_gains(const Gains& gains) noexcept { return impmap_controller_set_gains(c_, gains.get()); }

  /// The C handle.
  impmap_controller* get() noexcept { return c_; }

 private:
  impmap_controller* c_ = nullptr;
};

}  // namespace impmap

#endif  // IMPMAP_HPP
