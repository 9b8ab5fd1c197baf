#include "server/metrics/prometheus.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace mg::prom {

void Counter::Increment(double amount) {
  if (!(amount >= 0)) return;  // counters only go up (NaN rejected too)
  std::lock_guard<std::mutex> lock(mu_);
  value_ += amount;
}
double Counter::Value() const {
  std::lock_guard<std::mutex> lock(mu_);
  return value_;
}

void Gauge::Set(double value) {
  std::lock_guard<std::mutex> lock(mu_);
  value_ = value;
}
void Gauge::Increment(double amount) {
  std::lock_guard<std::mutex> lock(mu_);
  value_ += amount;
}
void Gauge::Decrement(double amount) { Increment(-amount); }
double Gauge::Value() const {
  std::lock_guard<std::mutex> lock(mu_);
  return value_;
}

Histogram::Histogram(BucketBoundaries upper_bounds)
    : bounds_(std::move(upper_bounds)), counts_(bounds_.size() + 1, 0) {}

void Histogram::Observe(double value) {
  // First bucket whose upper bound is >= value ("le" semantics).
  size_t bucket =
      std::lower_bound(bounds_.begin(), bounds_.end(), value) - bounds_.begin();
  std::lock_guard<std::mutex> lock(mu_);
  ++counts_[bucket];
  sum_ += value;
  ++count_;
}

Histogram::Snapshot Histogram::Collect() const {
  std::lock_guard<std::mutex> lock(mu_);
  Snapshot s;
  s.bounds = bounds_;
  uint64_t running = 0;
  for (uint64_t c : counts_) {
    running += c;
    s.cumulative.push_back(running);
  }
  s.sum = sum_;
  s.count = count_;
  return s;
}

std::string EscapeLabelValue(const std::string& value) {
  std::string out;
  for (char c : value) {
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '"') {
      out += "\\\"";
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out;
}

std::string FormatValue(double value) {
  if (std::isnan(value)) return "NaN";
  if (std::isinf(value)) return value > 0 ? "+Inf" : "-Inf";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.17g", value);
  return buf;
}

namespace {

std::string LabelText(const Labels& labels, const std::string& extra_key = "",
                      const std::string& extra_value = "") {
  if (labels.empty() && extra_key.empty()) return "";
  std::string out = "{";
  bool first = true;
  for (const auto& [k, v] : labels) {
    if (!first) out += ",";
    out += k + "=\"" + EscapeLabelValue(v) + "\"";
    first = false;
  }
  if (!extra_key.empty()) {
    if (!first) out += ",";
    out += extra_key + "=\"" + EscapeLabelValue(extra_value) + "\"";
  }
  return out + "}";
}

std::string EscapeHelp(const std::string& help) {
  std::string out;
  for (char c : help) {
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out;
}

const char* TypeName(MetricType type) {
  switch (type) {
    case MetricType::kCounter:
      return "counter";
    case MetricType::kGauge:
      return "gauge";
    case MetricType::kHistogram:
      return "histogram";
  }
  return "untyped";
}

}  // namespace

void FamilyBase::Serialize(std::string* out) const {
  *out += "# HELP " + name_ + " " + EscapeHelp(help_) + "\n";
  *out += "# TYPE " + name_ + " " + TypeName(type_) + "\n";
  SerializeSamples(out);
}

template <>
void Family<Counter>::SerializeSamples(std::string* out) const {
  std::lock_guard<std::mutex> lock(mu_);
  for (const auto& [labels, m] : metrics_) {
    *out += name() + LabelText(labels) + " " + FormatValue(m->Value()) + "\n";
  }
}

template <>
void Family<Gauge>::SerializeSamples(std::string* out) const {
  std::lock_guard<std::mutex> lock(mu_);
  for (const auto& [labels, m] : metrics_) {
    *out += name() + LabelText(labels) + " " + FormatValue(m->Value()) + "\n";
  }
}

template <>
void Family<Histogram>::SerializeSamples(std::string* out) const {
  std::lock_guard<std::mutex> lock(mu_);
  for (const auto& [labels, m] : metrics_) {
    Histogram::Snapshot s = m->Collect();
    for (size_t i = 0; i < s.bounds.size(); ++i) {
      *out += name() + "_bucket" +
              LabelText(labels, "le", FormatValue(s.bounds[i])) + " " +
              std::to_string(s.cumulative[i]) + "\n";
    }
    *out += name() + "_bucket" + LabelText(labels, "le", "+Inf") + " " +
            std::to_string(s.count) + "\n";
    *out +=
        name() + "_sum" + LabelText(labels) + " " + FormatValue(s.sum) + "\n";
    *out += name() + "_count" + LabelText(labels) + " " +
            std::to_string(s.count) + "\n";
  }
}

namespace {
template <typename T>
MetricType TypeOf();
template <>
MetricType TypeOf<Counter>() {
  return MetricType::kCounter;
}
template <>
MetricType TypeOf<Gauge>() {
  return MetricType::kGauge;
}
template <>
MetricType TypeOf<Histogram>() {
  return MetricType::kHistogram;
}
}  // namespace

template <typename T>
Family<T>& Registry::Register(const std::string& name,
                              const std::string& help) {
  std::lock_guard<std::mutex> lock(mu_);
  for (const auto& f : families_) {
    if (f->name() == name) {
      throw std::logic_error("metric family registered twice: " + name);
    }
  }
  auto family = std::make_unique<Family<T>>(name, help, TypeOf<T>());
  Family<T>& ref = *family;
  families_.push_back(std::move(family));
  return ref;
}

template Family<Counter>& Registry::Register<Counter>(const std::string&,
                                                      const std::string&);
template Family<Gauge>& Registry::Register<Gauge>(const std::string&,
                                                  const std::string&);
template Family<Histogram>& Registry::Register<Histogram>(const std::string&,
                                                          const std::string&);

std::string Registry::Serialize() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::string out;
  for (const auto& f : families_) f->Serialize(&out);
  return out;
}

}  // namespace mg::prom
