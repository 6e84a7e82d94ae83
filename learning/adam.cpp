#include "learning/adam.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/file_io.h"

namespace wts::learning {

bool AdamOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why != nullptr) *why = m;
    return false;
  };
  if (!(lr > 0) || !std::isfinite(lr)) return fail("adam: lr must be > 0, got " + std::to_string(lr));
  if (!(beta1 >= 0 && beta1 < 1)) return fail("adam: beta1 must be in [0, 1), got " + std::to_string(beta1));
  if (!(beta2 >= 0 && beta2 < 1)) return fail("adam: beta2 must be in [0, 1), got " + std::to_string(beta2));
  if (!(eps > 0)) return fail("adam: eps must be > 0, got " + std::to_string(eps));
  if (!(weight_decay >= 0))
    return fail("adam: weight_decay must be >= 0, got " + std::to_string(weight_decay));
  if (!(clip_grad_norm >= 0)) {
    return fail("adam: clip_grad_norm must be >= 0, got " + std::to_string(clip_grad_norm));
  }
  return true;
}

template <typename T>
Adam<T>::Adam(std::size_t n, const AdamOptions& options) : options_(options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError(why);
  m_.setZero(static_cast<Eigen::Index>(n));
  v_.setZero(static_cast<Eigen::Index>(n));
}

template <typename T>
double Adam<T>::Step(Eigen::Ref<Vector> p, const Eigen::Ref<const Vector>& g) {
  if (p.size() != m_.size() || g.size() != m_.size()) {
    throw InternalError("adam: expected " + std::to_string(m_.size()) + " parameters and gradients, got " +
                        std::to_string(p.size()) + " and " + std::to_string(g.size()));
  }
  double sq = 0;
  for (Eigen::Index i = 0; i < g.size(); ++i) sq += static_cast<double>(g[i]) * static_cast<double>(g[i]);
  const double norm = std::sqrt(sq);
  if (!std::isfinite(norm)) throw InputError("adam: non-finite gradient (norm " + std::to_string(norm) + ")");
  double clip = 1;
  if (options_.clip_grad_norm > 0 && norm > options_.clip_grad_norm)
    clip = options_.clip_grad_norm / (norm + 1e-6);
  ++step_;
  const double b1 = options_.beta1, b2 = options_.beta2;
  const double bc1 = 1 - std::pow(b1, static_cast<double>(step_));
  const double bc2 = 1 - std::pow(b2, static_cast<double>(step_));
  const T lr = static_cast<T>(options_.lr);
  const T decay = static_cast<T>(1 - options_.lr * options_.weight_decay);
  const T c = static_cast<T>(clip), tb1 = static_cast<T>(b1), tb2 = static_cast<T>(b2);
  const T ibc1 = static_cast<T>(1 / bc1), ibc2 = static_cast<T>(1 / bc2), eps = static_cast<T>(options_.eps);
  T* pp = p.data();
  T* mp = m_.data();
  T* vp = v_.data();
  const T* gp = g.data();
  for (Eigen::Index i = 0; i < g.size(); ++i) {
    const T gi = c * gp[i];
    mp[i] = tb1 * mp[i] + (T(1) - tb1) * gi;
    vp[i] = tb2 * vp[i] + (T(1) - tb2) * gi * gi;
    const T mhat = mp[i] * ibc1;
    const T vhat = vp[i] * ibc2;
    pp[i] = decay * pp[i] - lr * mhat / (std::sqrt(vhat) + eps);
  }
  return norm;
}

template <typename T>
void Adam<T>::Restore(std::int64_t step, const Vector& m, const Vector& v) {
  if (m.size() != m_.size() || v.size() != v_.size() || step < 0) {
    throw InputError("adam: state of size " + std::to_string(m.size()) + "/" + std::to_string(v.size()) +
                     " does not fit " + std::to_string(m_.size()) + " parameters");
  }
  step_ = step;
  m_ = m;
  v_ = v;
}

template <typename T>
void Adam<T>::SaveState(const std::string& path) const {
  WriteAtomicWith(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError(path + ": cannot write Adam state");
    nlohmann::json h = {{"format", "wts-adam-1"}, {"step", step_}, {"size", m_.size()}};
    out << h.dump() << "\n";
    std::vector<double> buf(static_cast<std::size_t>(m_.size()));
    for (const Vector* x : {&m_, &v_}) {
      for (Eigen::Index i = 0; i < x->size(); ++i)
        buf[static_cast<std::size_t>(i)] = static_cast<double>((*x)[i]);
      out.write(reinterpret_cast<const char*>(buf.data()),
                static_cast<std::streamsize>(buf.size() * sizeof(double)));
    }
    out.close();
    if (!out) throw IoError(path + ": write failed");
  });
}

template <typename T>
void Adam<T>::LoadState(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open Adam state");
  std::string line;
  std::getline(in, line);
  nlohmann::json h;
  try {
    h = nlohmann::json::parse(line);
  } catch (const std::exception&) {
    throw InputError(path + ": not an Adam state file (bad header)");
  }
  if (!h.is_object() || h.value("format", "") != "wts-adam-1") {
    throw InputError(path + ": not an Adam state file (format is not wts-adam-1)");
  }
  const auto n = h.at("size").get<std::int64_t>();
  if (n != m_.size()) {
    throw InputError(path + ": Adam state has " + std::to_string(n) + " entries, the model " +
                     std::to_string(m_.size()));
  }
  std::vector<double> buf(static_cast<std::size_t>(n));
  Vector m(n), v(n);
  for (Vector* x : {&m, &v}) {
    in.read(reinterpret_cast<char*>(buf.data()), static_cast<std::streamsize>(buf.size() * sizeof(double)));
    if (in.gcount() != static_cast<std::streamsize>(buf.size() * sizeof(double))) {
      throw InputError(path + ": truncated Adam state");
    }
    for (Eigen::Index i = 0; i < n; ++i) (*x)[i] = static_cast<T>(buf[static_cast<std::size_t>(i)]);
  }
  Restore(h.at("step").get<std::int64_t>(), m, v);
}

template class Adam<float>;
template class Adam<double>;

}  // namespace wts::learning
