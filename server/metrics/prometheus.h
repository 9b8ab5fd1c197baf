// A small Prometheus client shaped like prometheus-cpp: a Registry owns
// metric Families; Family<T>::Add(labels) returns one labelled metric.
// Serialize() writes the text exposition format 0.0.4.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace mg::prom {

using Labels = std::map<std::string, std::string>;

class Counter {
 public:
  void Increment(double amount = 1);  // amount < 0 is ignored
  double Value() const;

 private:
  mutable std::mutex mu_;
  double value_ = 0;
};

class Gauge {
 public:
  void Set(double value);
  void Increment(double amount = 1);
  void Decrement(double amount = 1);
  double Value() const;

 private:
  mutable std::mutex mu_;
  double value_ = 0;
};

using BucketBoundaries = std::vector<double>;

class Histogram {
 public:
  explicit Histogram(BucketBoundaries upper_bounds);  // ascending
  void Observe(double value);

  struct Snapshot {
    BucketBoundaries bounds;
    std::vector<uint64_t> cumulative;  // one per bound, then +Inf
    double sum = 0;
    uint64_t count = 0;
  };
  Snapshot Collect() const;

 private:
  const BucketBoundaries bounds_;
  mutable std::mutex mu_;
  std::vector<uint64_t> counts_;  // per bucket (not cumulative) + overflow
  double sum_ = 0;
  uint64_t count_ = 0;
};

enum class MetricType { kCounter, kGauge, kHistogram };

// Type-erased family so the Registry can hold all three kinds.
class FamilyBase {
 public:
  FamilyBase(std::string name, std::string help, MetricType type)
      : name_(std::move(name)), help_(std::move(help)), type_(type) {}
  virtual ~FamilyBase() = default;
  const std::string& name() const { return name_; }
  void Serialize(std::string* out) const;

 protected:
  virtual void SerializeSamples(std::string* out) const = 0;

 private:
  std::string name_, help_;
  MetricType type_;
};

template <typename T>
class Family : public FamilyBase {
 public:
  using FamilyBase::FamilyBase;

  // Returns the metric for `labels`, creating it with `args` on first use.
  template <typename... Args>
  T& Add(const Labels& labels, Args&&... args) {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = metrics_.find(labels);
    if (it == metrics_.end()) {
      it =
          metrics_
              .emplace(labels, std::make_unique<T>(std::forward<Args>(args)...))
              .first;
    }
    return *it->second;
  }
  void Remove(const Labels& labels) {
    std::lock_guard<std::mutex> lock(mu_);
    metrics_.erase(labels);
  }

 protected:
  void SerializeSamples(std::string* out) const override;

 private:
  mutable std::mutex mu_;
  std::map<Labels, std::unique_ptr<T>> metrics_;
};

template <>
void Family<Counter>::SerializeSamples(std::string* out) const;
template <>
void Family<Gauge>::SerializeSamples(std::string* out) const;
template <>
void Family<Histogram>::SerializeSamples(std::string* out) const;

class Registry {
 public:
  template <typename T>
  Family<T>& Register(const std::string& name, const std::string& help);
  std::string Serialize() const;

 private:
  mutable std::mutex mu_;
  std::vector<std::unique_ptr<FamilyBase>> families_;
};

// Builder in the prometheus-cpp style:
//   auto& f = BuildCounter().Name("x_total").Help("...").Register(registry);
template <typename T>
class Builder {
 public:
  Builder& Name(std::string name) {
    name_ = std::move(name);
    return *this;
  }
  Builder& Help(std::string help) {
    help_ = std::move(help);
    return *this;
  }
  Family<T>& Register(Registry& registry) {
    return registry.Register<T>(name_, help_);
  }

 private:
  std::string name_, help_;
};

inline Builder<Counter> BuildCounter() { return {}; }
inline Builder<Gauge> BuildGauge() { return {}; }
inline Builder<Histogram> BuildHistogram() { return {}; }

// Label-value escaping and sample-value formatting of the text format.
std::string EscapeLabelValue(const std::string& value);
std::string FormatValue(double value);

}  // namespace mg::prom
