#pragma once
#include <cstdint>
#include <functional>
#include <optional>
#include <random>
#include <string>
#include <unordered_map>
#include <variant>
#include <vector>

#include <Eigen/Core>

/// The mixed design space of a search: continuous, integer and categorical variables, conditional activity and a
/// validity callback. Knows nothing of mills; the mill layer builds one from its config.
namespace liftopt::optimizer {

/// A real variable on [lower, upper].
struct Continuous {
  static constexpr const char* kind = "continuous";
  double lower = 0, upper = 1;
};

/// An integer variable on {lower, ..., upper}.
struct Integer {
  static constexpr const char* kind = "integer";
  long lower = 0, upper = 1;
};

/// A categorical variable; its value is the index of one of `choices`.
struct Categorical {
  static constexpr const char* kind = "categorical";
  std::vector<std::string> choices;
};

using Domain = std::variant<Continuous, Integer, Categorical>;

/// Active only when the (earlier) categorical variable `parent` takes one of `choices`.
struct WhenChoice {
  std::string parent;
  std::vector<std::string> choices;
};

/// Active only when the (earlier) integer variable `parent` is not zero (e.g. no profile when count = 0).
struct WhenNonZero {
  std::string parent;
};

using Condition = std::variant<WhenChoice, WhenNonZero>;

/// One design variable: a name, its domain and an optional activity condition. A variable whose parent is
/// inactive is inactive too, so conditions nest.
struct Variable {
  std::string name;
  Domain domain;
  std::optional<Condition> active_when;
};

/// One point of the design space: one number per variable (integers hold whole numbers, categoricals the index of
/// the choice). Inactive variables hold a canonical value (lower bound / first choice), so equal designs compare
/// equal and hash equal.
struct Design {
  std::vector<double> values;
  friend bool operator==(const Design&, const Design&) = default;
};

/// Hash of a canonical design (bitwise on the values).
struct DesignHash {
  std::size_t operator()(const Design& d) const noexcept;
};

/// How close two designs' continuous values may be, as a share of each variable's range, for the search to count
/// them as one design. A relaxed acquisition maximum rounds onto the bounds only up to the optimizer's tolerance
/// (1 - 3e-9 of the range, say), so exact equality let a batch hold two designs that print, and simulate, alike.
/// 1e-6 of a range is far below any physical difference a mill design can make (0.000025 deg of a 25 deg
/// face-angle range) and above the maximiser's roundoff.
inline constexpr double same_design_tolerance = 1e-6;

class DesignSpace;

/// The designs a search has taken (run, running or chosen), found again up to same_design_tolerance: equal
/// integers and categories, and every continuous value within the tolerance times its range. Designs are looked
/// up with their inactive variables canonical (DesignSpace::canonical_inactive), so a variable that is inactive
/// never tells two designs apart, and a value outside its domain (an invalid row) is not clamped onto a design.
class DesignSet {
 public:
  DesignSet() = default;
  /// An empty set over `space` (kept by pointer: the space must outlive the set).
  explicit DesignSet(const DesignSpace& space);
  /// Whether a design the same as `d` is in the set.
  bool contains(const Design& d) const;
  /// Adds `d` (canonical); false when a design the same as it was in the set already (then nothing is added).
  bool insert(const Design& d);
  std::size_t size() const { return size_; }

 private:
  const DesignSpace* space_ = nullptr;
  // by the hash of the discrete values (continuous ones zeroed): only designs in one bucket can be the same
  std::unordered_map<std::size_t, std::vector<Design>> buckets_;
  std::size_t size_ = 0;
  std::size_t bucket(const Design& d) const;
  // d as the set keeps it (canonical_inactive when it has the space's size), and whether `designs` holds it already
  Design kept(const Design& d) const;
  bool among(const std::vector<Design>& designs, const Design& c) const;
};

/// Validity of a design: an empty string when valid, otherwise the reason (e.g. the geometry layer's problems).
using Constraint = std::function<std::string(const Design&)>;

/// The search space: variables in order (parents before children) and the validity callback.
class DesignSpace {
 public:
  DesignSpace() = default;
  /// Checks names, bounds and conditions; throws core::InputError listing every problem.
  explicit DesignSpace(std::vector<Variable> variables, Constraint constraint = {});

  /// The variables, in order.
  const std::vector<Variable>& variables() const { return variables_; }
  /// Number of variables (the length of Design::values).
  std::size_t size() const { return variables_.size(); }
  /// Index of the variable called `name`; throws core::InputError naming the known variables.
  std::size_t index(const std::string& name) const;

  /// Which variables are active in `d` (conditions evaluated in order).
  std::vector<bool> active(const Design& d) const;
  /// `d` with integers rounded, values clamped to their domains and inactive variables set to canonical values.
  Design canonical(Design d) const;
  /// `d` with its inactive variables (as canonical(d) has them) at their canonical values and its active values
  /// as they are: a design written elsewhere (a reservation) taken as the search stores it, without the clamping
  /// and rounding that would make a value outside its domain another design. canonical(d) for a design whose
  /// active values are all in their domains.
  Design canonical_inactive(Design d) const;
  /// Empty when `d` is within the domains and satisfies the constraint, otherwise the reason (naming the first
  /// variable outside its domain, with its value and what is allowed).
  std::string invalid_reason(const Design& d) const;

  /// The value of variable `name` (a number; for a categorical, the choice's index).
  double value(const Design& d, const std::string& name) const { return d.values.at(index(name)); }
  /// The chosen label of categorical `name`.
  const std::string& choice(const Design& d, const std::string& name) const;

  /// Uniform random design (canonical; not checked against the constraint).
  Design random(std::mt19937_64& rng) const;
  /// `n` designs from a Latin hypercube: each continuous/integer/categorical axis is split into `n` strata.
  std::vector<Design> latin_hypercube(std::size_t n, std::mt19937_64& rng) const;
  /// A random neighbour of `d`: continuous values moved by N(0, scale * range), integers by +-1 and categories
  /// re-drawn with probability `scale` (at least one variable changes when possible).
  Design perturb(const Design& d, double scale, std::mt19937_64& rng) const;

  /// Width of the GP input vector: one per continuous or integer variable, one per choice of a categorical.
  int encoded_size() const { return encoded_size_; }
  /// GP input of a design, each coordinate in [0, 1]: continuous scaled; integer v -> (v - lo + 0.5)/(hi - lo + 1),
  /// i.e. the centre of its cell in the relaxation [lo - 0.5, hi + 0.5]; categorical -> one-hot. Inactive
  /// variables encode as 0. Because every design handed to the GP is already rounded / one-hot, the kernel sees
  /// only transformed inputs T(x), as in Garrido-Merchan & Hernandez-Lobato (2020).
  Eigen::VectorXd encode(const Design& d) const;
  /// The canonical design nearest to a GP input z in [0, 1]^encoded_size() (the inverse of encode on its image):
  /// continuous scaled back, an integer's cell of the relaxation rounded, a categorical's largest one-hot entry.
  /// For acquisitions maximised over the relaxed box (the multi-fidelity search's choose_design_and_level).
  Design decode(const Eigen::VectorXd& z) const;
  /// Indices of the continuous variables (the ones a local optimizer may move smoothly).
  std::vector<std::size_t> continuous_indices() const;

  /// Whether `a` and `b` are the same design: with their inactive variables canonical (canonical_inactive), they
  /// have equal integers and categories and every continuous value within `tolerance` times its range (0: bitwise
  /// equal values). A value outside its domain is compared as it is, never clamped onto one inside.
  bool same(const Design& a, const Design& b, double tolerance = same_design_tolerance) const;

  /// Canonical text of a design, `name=value` with 17 significant digits; the archive's unique key.
  std::string key(const Design& d) const;
  /// JSON object `{"name": value, ...}`, categoricals as their label, inactive variables omitted.
  std::string to_json(const Design& d) const;
  /// Text that identifies the space (names, kinds, bounds, choices, conditions), to check a resumed archive.
  std::string definition() const;

 private:
  std::vector<Variable> variables_;
  Constraint constraint_;
  std::vector<int> encoded_offset_;
  std::vector<int> parent_;  // index of the parent variable or -1
  int encoded_size_ = 0;
};

}  // namespace liftopt::optimizer
