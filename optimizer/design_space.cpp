#include "optimizer/design_space.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numeric>
#include <stdexcept>

#include "core/error.hpp"

namespace liftopt::optimizer {
namespace {

template <class... F>
struct Overload : F... {
  using F::operator()...;
};
template <class... F>
Overload(F...) -> Overload<F...>;

// Shortest text that reads back to the same double.
std::string number(double v) {
  char buf[40];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

const std::string& parent_name(const Condition& c) {
  return std::visit([](const auto& x) -> const std::string& { return x.parent; }, c);
}

}  // namespace

std::size_t DesignHash::operator()(const Design& d) const noexcept {
  std::size_t h = 1469598103934665603ull;
  for (double v : d.values) {
    std::uint64_t bits = 0;
    const double z = v == 0.0 ? 0.0 : v;  // +0 and -0 hash alike, as they compare equal
    std::memcpy(&bits, &z, sizeof bits);
    h = (h ^ bits) * 1099511628211ull;
  }
  return h;
}

DesignSpace::DesignSpace(std::vector<Variable> variables, Constraint constraint)
    : variables_(std::move(variables)), constraint_(std::move(constraint)) {
  std::vector<std::string> problems;
  for (std::size_t i = 0; i < variables_.size(); ++i) {
    const auto& v = variables_[i];
    if (v.name.empty()) problems.push_back("variable " + std::to_string(i) + ": empty name");
    for (std::size_t j = 0; j < i; ++j)
      if (variables_[j].name == v.name) problems.push_back("variable '" + v.name + "' defined twice");
    std::visit(Overload{[&](const Continuous& c) {
                          if (!(c.lower < c.upper) || !std::isfinite(c.lower) || !std::isfinite(c.upper))
                            problems.push_back("variable '" + v.name + "': need finite lower < upper (got " +
                                               number(c.lower) + ", " + number(c.upper) + ")");
                        },
                        [&](const Integer& c) {
                          if (c.lower > c.upper)
                            problems.push_back("variable '" + v.name + "': need lower <= upper (got " +
                                               std::to_string(c.lower) + ", " + std::to_string(c.upper) + ")");
                        },
                        [&](const Categorical& c) {
                          if (c.choices.empty()) problems.push_back("variable '" + v.name + "': no choices");
                        }},
               v.domain);
    int parent = -1;
    if (v.active_when) {
      const std::string& pn = parent_name(*v.active_when);
      for (std::size_t j = 0; j < i; ++j)
        if (variables_[j].name == pn) parent = static_cast<int>(j);
      if (parent < 0) {
        problems.push_back("variable '" + v.name + "': condition on unknown or later variable '" + pn + "'");
      } else {
        const auto& pd = variables_[parent].domain;
        std::visit(Overload{[&](const WhenChoice& w) {
                              const auto* cat = std::get_if<Categorical>(&pd);
                              if (!cat) {
                                problems.push_back("variable '" + v.name + "': parent '" + pn + "' is not categorical");
                                return;
                              }
                              for (const auto& c : w.choices)
                                if (std::find(cat->choices.begin(), cat->choices.end(), c) == cat->choices.end())
                                  problems.push_back("variable '" + v.name + "': parent '" + pn + "' has no choice '" +
                                                     c + "'");
                            },
                            [&](const WhenNonZero&) {
                              if (!std::holds_alternative<Integer>(pd))
                                problems.push_back("variable '" + v.name + "': parent '" + pn + "' is not an integer");
                            }},
                   *v.active_when);
      }
    }
    parent_.push_back(parent);
    encoded_offset_.push_back(encoded_size_);
    if (const auto* cat = std::get_if<Categorical>(&v.domain))
      encoded_size_ += static_cast<int>(std::max<std::size_t>(cat->choices.size(), 1));
    else
      encoded_size_ += 1;
  }
  if (!problems.empty()) throw core::InputError(problems);
}

std::size_t DesignSpace::index(const std::string& name) const {
  for (std::size_t i = 0; i < variables_.size(); ++i)
    if (variables_[i].name == name) return i;
  std::string known;
  for (const auto& v : variables_) known += (known.empty() ? "" : ", ") + v.name;
  throw core::InputError("unknown design variable '" + name + "' (known: " + known + ")");
}

std::vector<bool> DesignSpace::active(const Design& d) const {
  std::vector<bool> on(variables_.size(), true);
  for (std::size_t i = 0; i < variables_.size(); ++i) {
    const auto& v = variables_[i];
    if (!v.active_when) continue;
    const int p = parent_[i];
    if (!on[p]) {
      on[i] = false;
      continue;
    }
    const double pv = d.values[p];
    on[i] = std::visit(Overload{[&](const WhenChoice& w) {
                                  const auto& cat = std::get<Categorical>(variables_[p].domain);
                                  const auto k = static_cast<std::size_t>(pv);
                                  return k < cat.choices.size() &&
                                         std::find(w.choices.begin(), w.choices.end(), cat.choices[k]) !=
                                             w.choices.end();
                                },
                                [&](const WhenNonZero&) { return pv != 0.0; }},
                       *v.active_when);
  }
  return on;
}

Design DesignSpace::canonical(Design d) const {
  d.values.resize(variables_.size(), 0.0);
  for (std::size_t i = 0; i < variables_.size(); ++i) {
    double& x = d.values[i];
    std::visit(Overload{[&](const Continuous& c) { x = std::clamp(std::isfinite(x) ? x : c.lower, c.lower, c.upper); },
                        [&](const Integer& c) {
                          x = std::clamp(std::round(std::isfinite(x) ? x : double(c.lower)), double(c.lower),
                                         double(c.upper));
                        },
                        [&](const Categorical& c) {
                          x = std::clamp(std::round(std::isfinite(x) ? x : 0.0), 0.0, double(c.choices.size() - 1));
                        }},
               variables_[i].domain);
    if (x == 0.0) x = 0.0;  // no negative zero in keys
  }
  const auto on = active(d);
  for (std::size_t i = 0; i < variables_.size(); ++i) {
    if (on[i]) continue;
    d.values[i] = std::visit(Overload{[](const Continuous& c) { return c.lower; },
                                      [](const Integer& c) { return double(c.lower); },
                                      [](const Categorical&) { return 0.0; }},
                             variables_[i].domain);
  }
  return d;
}

Design DesignSpace::canonical_inactive(Design d) const {
  const Design c = canonical(d);
  d.values.resize(variables_.size(), 0.0);
  const auto on = active(c);
  for (std::size_t i = 0; i < variables_.size(); ++i) {
    if (!on[i]) d.values[i] = c.values[i];
    if (d.values[i] == 0.0) d.values[i] = 0.0;  // no negative zero in keys
  }
  return d;
}

std::string DesignSpace::invalid_reason(const Design& d) const {
  if (d.values.size() != variables_.size())
    return "design has " + std::to_string(d.values.size()) + " values, the space has " +
           std::to_string(variables_.size()) + " variables";
  const Design c = canonical(d);
  const auto on = active(c);
  for (std::size_t i = 0; i < variables_.size(); ++i) {
    const double x = d.values[i];
    if (x == c.values[i]) continue;
    const std::string what = "design variable '" + variables_[i].name + "' ";
    if (!on[i]) return what + "is inactive in this design and holds another value than its canonical one (got " + number(x) +
                       "; allowed " + number(c.values[i]) + ")";
    return std::visit(
        Overload{[&](const Continuous& v) {
                   return what + "is outside its domain (got " + number(x) + "; allowed " + number(v.lower) + " to " + number(v.upper) + ")";
                 },
                 [&](const Integer& v) {
                   return what + (std::isfinite(x) && x == std::round(x) ? "is outside its domain" : "is not a whole number") + " (got " +
                          number(x) + "; allowed " + std::to_string(v.lower) + " to " + std::to_string(v.upper) + ")";
                 },
                 [&](const Categorical& v) {
                   std::string labels;
                   for (const auto& choice : v.choices) labels += (labels.empty() ? "" : ", ") + choice;
                   return what + "holds no choice (got index " + number(x) + "; allowed 0 to " + std::to_string(v.choices.size() - 1) +
                          ": " + labels + ")";
                 }},
        variables_[i].domain);
  }
  if (constraint_) return constraint_(d);
  return {};
}

const std::string& DesignSpace::choice(const Design& d, const std::string& name) const {
  const auto i = index(name);
  const auto* cat = std::get_if<Categorical>(&variables_[i].domain);
  if (!cat) throw core::InputError("design variable '" + name + "' is not categorical");
  return cat->choices.at(static_cast<std::size_t>(d.values.at(i)));
}

Design DesignSpace::random(std::mt19937_64& rng) const {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Design d;
  for (const auto& v : variables_)
    d.values.push_back(std::visit(
        Overload{[&](const Continuous& c) { return c.lower + u(rng) * (c.upper - c.lower); },
                 [&](const Integer& c) {
                   return std::min(double(c.upper), std::floor(c.lower + u(rng) * double(c.upper - c.lower + 1)));
                 },
                 [&](const Categorical& c) {
                   return std::min(double(c.choices.size() - 1), std::floor(u(rng) * double(c.choices.size())));
                 }},
        v.domain));
  return canonical(std::move(d));
}

std::vector<Design> DesignSpace::latin_hypercube(std::size_t n, std::mt19937_64& rng) const {
  std::vector<Design> out(n);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<std::size_t> perm(n);
  for (const auto& v : variables_) {
    std::iota(perm.begin(), perm.end(), 0);
    std::shuffle(perm.begin(), perm.end(), rng);
    for (std::size_t k = 0; k < n; ++k) {
      const double t = (double(perm[k]) + u(rng)) / double(n);  // one sample in each stratum
      out[k].values.push_back(std::visit(
          Overload{[&](const Continuous& c) { return c.lower + t * (c.upper - c.lower); },
                   [&](const Integer& c) {
                     return std::min(double(c.upper), std::floor(c.lower + t * double(c.upper - c.lower + 1)));
                   },
                   [&](const Categorical& c) {
                     return std::min(double(c.choices.size() - 1), std::floor(t * double(c.choices.size())));
                   }},
          v.domain));
    }
  }
  for (auto& d : out) d = canonical(std::move(d));
  return out;
}

Design DesignSpace::perturb(const Design& d, double scale, std::mt19937_64& rng) const {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  const auto on = active(d);
  for (int attempt = 0; attempt < 20; ++attempt) {
    Design e = d;
    for (std::size_t i = 0; i < variables_.size(); ++i) {
      if (!on[i]) continue;
      double& x = e.values[i];
      std::visit(Overload{[&](const Continuous& c) { x += scale * (c.upper - c.lower) * g(rng); },
                          [&](const Integer& c) {
                            if (u(rng) < std::max(scale, 0.15)) x += u(rng) < 0.5 ? -1.0 : 1.0;
                          },
                          [&](const Categorical& c) {
                            if (u(rng) < scale) x = std::floor(u(rng) * double(c.choices.size()));
                          }},
                 variables_[i].domain);
    }
    e = canonical(std::move(e));
    if (!(e == d)) return e;
  }
  return d;
}

Eigen::VectorXd DesignSpace::encode(const Design& d) const {
  Eigen::VectorXd z = Eigen::VectorXd::Zero(encoded_size_);
  const auto on = active(d);
  for (std::size_t i = 0; i < variables_.size(); ++i) {
    if (!on[i]) continue;
    const int o = encoded_offset_[i];
    const double x = d.values[i];
    std::visit(Overload{[&](const Continuous& c) { z[o] = (x - c.lower) / (c.upper - c.lower); },
                        [&](const Integer& c) { z[o] = (x - double(c.lower) + 0.5) / double(c.upper - c.lower + 1); },
                        [&](const Categorical&) { z[o + static_cast<int>(x)] = 1.0; }},
               variables_[i].domain);
  }
  return z;
}

Design DesignSpace::decode(const Eigen::VectorXd& z) const {
  Design d;
  d.values.assign(variables_.size(), 0.0);
  for (std::size_t i = 0; i < variables_.size(); ++i) {
    const int o = encoded_offset_[i];
    const double u = o < z.size() ? std::clamp(z[o], 0.0, 1.0) : 0.0;
    d.values[i] = std::visit(
        Overload{[&](const Continuous& c) { return c.lower + u * (c.upper - c.lower); },
                 [&](const Integer& c) { return std::floor(double(c.lower) + u * double(c.upper - c.lower + 1)); },
                 [&](const Categorical& c) {
                   std::size_t best = 0;
                   for (std::size_t k = 1; k < c.choices.size(); ++k)
                     if (o + static_cast<int>(k) < z.size() && z[o + static_cast<int>(k)] > z[o + static_cast<int>(best)]) best = k;
                   return double(best);
                 }},
        variables_[i].domain);
  }
  return canonical(std::move(d));
}

std::vector<std::size_t> DesignSpace::continuous_indices() const {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < variables_.size(); ++i)
    if (std::holds_alternative<Continuous>(variables_[i].domain)) out.push_back(i);
  return out;
}

std::string DesignSpace::key(const Design& d) const {
  std::string s;
  for (std::size_t i = 0; i < variables_.size(); ++i)
    s += (i ? ";" : "") + variables_[i].name + "=" + number(i < d.values.size() ? d.values[i] : 0.0);
  return s;
}

namespace {

// `same` of two canonical designs.
bool close(const std::vector<Variable>& variables, const Design& a, const Design& b, double tolerance) {
  for (std::size_t i = 0; i < variables.size(); ++i) {
    const double x = a.values[i], y = b.values[i];
    if (const auto* c = std::get_if<Continuous>(&variables[i].domain)) {
      if (!(std::abs(x - y) <= tolerance * (c->upper - c->lower))) return false;
    } else if (x != y) {
      return false;
    }
  }
  return true;
}

}  // namespace

bool DesignSpace::same(const Design& a, const Design& b, double tolerance) const {
  if (a.values.size() != variables_.size() || b.values.size() != variables_.size()) return a == b;
  return close(variables_, canonical_inactive(a), canonical_inactive(b), tolerance);
}

DesignSet::DesignSet(const DesignSpace& space) : space_(&space) {}

std::size_t DesignSet::bucket(const Design& d) const {
  Design discrete = d;
  for (std::size_t i = 0; i < discrete.values.size() && i < space_->size(); ++i)
    if (std::holds_alternative<Continuous>(space_->variables()[i].domain)) discrete.values[i] = 0.0;
  return DesignHash{}(discrete);
}

Design DesignSet::kept(const Design& d) const { return d.values.size() == space_->size() ? space_->canonical_inactive(d) : d; }

bool DesignSet::among(const std::vector<Design>& designs, const Design& c) const {
  for (const auto& e : designs)
    if (e.values.size() == c.values.size() && (c.values.size() == space_->size() ? close(space_->variables(), e, c, same_design_tolerance) : e == c))
      return true;
  return false;
}

bool DesignSet::contains(const Design& d) const {
  if (!space_) return false;
  const Design c = kept(d);
  const auto it = buckets_.find(bucket(c));
  return it != buckets_.end() && among(it->second, c);
}

bool DesignSet::insert(const Design& d) {
  if (!space_) throw std::logic_error("DesignSet::insert on a set without a design space");
  const Design c = kept(d);
  auto& b = buckets_[bucket(c)];
  if (among(b, c)) return false;
  b.push_back(c);
  ++size_;
  return true;
}

std::string DesignSpace::to_json(const Design& d) const {
  const auto on = active(d);
  std::string s = "{";
  bool first = true;
  for (std::size_t i = 0; i < variables_.size(); ++i) {
    if (!on[i]) continue;
    s += (first ? "" : ", ") + json_string(variables_[i].name) + ": ";
    first = false;
    if (const auto* cat = std::get_if<Categorical>(&variables_[i].domain))
      s += json_string(cat->choices.at(static_cast<std::size_t>(d.values[i])));
    else
      s += number(d.values[i]);
  }
  return s + "}";
}

std::string DesignSpace::definition() const {
  std::string s;
  for (const auto& v : variables_) {
    s += v.name + ":";
    s += std::visit(Overload{[](const Continuous& c) { return "continuous[" + number(c.lower) + "," + number(c.upper) + "]"; },
                             [](const Integer& c) {
                               return "integer[" + std::to_string(c.lower) + "," + std::to_string(c.upper) + "]";
                             },
                             [](const Categorical& c) {
                               std::string t = "categorical{";
                               for (std::size_t k = 0; k < c.choices.size(); ++k) t += (k ? "," : "") + c.choices[k];
                               return t + "}";
                             }},
                    v.domain);
    if (v.active_when)
      s += std::visit(Overload{[](const WhenChoice& w) {
                                 std::string t = " if " + w.parent + " in {";
                                 for (std::size_t k = 0; k < w.choices.size(); ++k) t += (k ? "," : "") + w.choices[k];
                                 return t + "}";
                               },
                               [](const WhenNonZero& w) { return " if " + w.parent + " != 0"; }},
                      *v.active_when);
    s += "\n";
  }
  return s;
}

}  // namespace liftopt::optimizer
