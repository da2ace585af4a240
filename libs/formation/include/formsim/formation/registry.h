// formsim formation: the registries of control laws, leader-state
// estimators and command filters.
//
// A component is registered once, with its name (as written in the .ini:
// `controller = NAME`), its .ini section (empty if it has no parameters),
// one line of documentation, its Params description (`visit`) and a
// factory. Everything else is derived from the registries: the scenario
// loader reads each registered section, the per-follower `controller =`,
// `estimator =` and `filters =` keys accept exactly the registered names,
// the unknown-section error lists the sections, and config/reference.ini
// documents them. Adding a controller is one new .h/.cpp pair and one
// registration line in registry.cpp (docs/extending.md).
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "formsim/core/params.h"

namespace formsim::formation {

class Controller;
class LeaderEstimator;
class CommandFilter;

/// A component's parameters behind a uniform face: a Params struct (defaults
/// in its initialisers, `void visit(params::Visitor&)`) of any type.
class ParamSet {
 public:
  virtual ~ParamSet() = default;
  virtual void visit(params::Visitor& v) = 0;
  virtual std::unique_ptr<ParamSet> clone() const = 0;
};

template <class P>
class ParamSetOf final : public ParamSet {
 public:
  P value;
  void visit(params::Visitor& v) override { value.visit(v); }
  std::unique_ptr<ParamSet> clone() const override {
    return std::make_unique<ParamSetOf>(*this);
  }
};

/// The parameters of every registered component, by .ini section: the
/// defaults, then whatever a config loaded into them. Copyable (deep).
class ParamBook {
 public:
  /// Every registered section with its defaults.
  ParamBook();
  ParamBook(const ParamBook& o);
  ParamBook& operator=(const ParamBook& o);
  ParamBook(ParamBook&&) noexcept = default;
  ParamBook& operator=(ParamBook&&) noexcept = default;

  /// The parameter set of `section`; throws std::out_of_range if unknown.
  ParamSet& at(const std::string& section);
  const ParamSet& at(const std::string& section) const;
  /// The typed parameters of `section` (throws std::logic_error if the
  /// section holds another type).
  template <class P>
  P& get(const std::string& section) {
    auto* p = dynamic_cast<ParamSetOf<P>*>(&at(section));
    if (!p) throw std::logic_error("[" + section + "] holds other parameters");
    return p->value;
  }
  template <class P>
  const P& get(const std::string& section) const {
    const auto* p = dynamic_cast<const ParamSetOf<P>*>(&at(section));
    if (!p) throw std::logic_error("[" + section + "] holds other parameters");
    return p->value;
  }
  /// Registered sections, in registration order.
  const std::vector<std::string>& sections() const { return order_; }

 private:
  std::map<std::string, std::unique_ptr<ParamSet>> sets_;
  std::vector<std::string> order_;
};

/// One registered component that makes `Product`s.
template <class Product>
struct Component {
  std::string name;     ///< as written in the .ini
  std::string section;  ///< its parameters' .ini section; empty: none
  std::string doc;      ///< one line, for reference.ini and --help
  /// Its parameters with their defaults (null if it has none).
  std::function<std::unique_ptr<ParamSet>()> defaults;
  /// Makes one from the loaded parameters.
  std::function<std::unique_ptr<Product>(const ParamBook&)> make;
  /// Controllers only: how many leaders the law follows (1, or 2 for
  /// separation-separation control).
  int leaders = 1;
  /// Filters only: it reads ControlInput::perception (the follower's scan
  /// and neighbours), so the simulator must feed it.
  bool perceives = false;
};

/// `c` with another factory (a component that also reads other sections).
template <class Product, class Make>
Component<Product> withMake(Component<Product> c, Make make) {
  c.make = std::move(make);
  return c;
}

/// `c`, marked as reading the follower's perception.
template <class Product>
Component<Product> perceiving(Component<Product> c) {
  c.perceives = true;
  return c;
}

/// An ordered set of components of one kind, looked up by name.
template <class Product>
class Registry {
 public:
  explicit Registry(const char* kind, std::vector<Component<Product>> entries)
      : kind_(kind), entries_(std::move(entries)) {}

  const std::vector<Component<Product>>& entries() const { return entries_; }
  /// The entry called `name` (exact), or null.
  const Component<Product>* find(const std::string& name) const {
    for (const auto& e : entries_)
      if (e.name == name) return &e;
    return nullptr;
  }
  std::vector<std::string> names() const {
    std::vector<std::string> n;
    for (const auto& e : entries_) n.push_back(e.name);
    return n;
  }
  /// Makes `name`; throws std::invalid_argument naming it if unknown.
  std::unique_ptr<Product> make(const std::string& name,
                                const ParamBook& params) const {
    const auto* e = find(name);
    if (!e) throw std::invalid_argument("unknown " + kind_ + " '" + name + "'");
    return e->make(params);
  }
  const std::string& kind() const { return kind_; }

 private:
  std::string kind_;
  std::vector<Component<Product>> entries_;
};

/// Registers `Impl`, constructed from its Params `P` read from `section`.
template <class Product, class Impl, class P>
Component<Product> component(std::string name, std::string section,
                             std::string doc, int leaders = 1) {
  Component<Product> c;
  c.name = std::move(name);
  c.section = section;
  c.doc = std::move(doc);
  c.defaults = [] { return std::make_unique<ParamSetOf<P>>(); };
  c.make = [section](const ParamBook& b) -> std::unique_ptr<Product> {
    return std::make_unique<Impl>(b.get<P>(section));
  };
  c.leaders = leaders;
  return c;
}

/// Registers `Impl`, which has no parameters.
template <class Product, class Impl>
Component<Product> component(std::string name, std::string doc) {
  Component<Product> c;
  c.name = std::move(name);
  c.doc = std::move(doc);
  c.make = [](const ParamBook&) -> std::unique_ptr<Product> {
    return std::make_unique<Impl>();
  };
  return c;
}

/// The control laws (`controller = NAME`).
const Registry<Controller>& controllers();
/// The leader-state estimators (`estimator = NAME`).
const Registry<LeaderEstimator>& estimators();
/// The command filters (`filters = NAME NAME ...`, applied in order).
const Registry<CommandFilter>& commandFilters();

}  // namespace formsim::formation
