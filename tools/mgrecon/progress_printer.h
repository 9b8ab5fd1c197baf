// Progress of a reconstruction on stderr: a redrawn bar on a terminal, plain
// lines (every `every` iterations and at stage ends) when piped.
#pragma once

#include <string>

#include "core/engine/progress.h"

namespace mg {

class ProgressPrinter : public ProgressSink {
 public:
  explicit ProgressPrinter(int every = 25);
  void OnProgress(const ProgressEvent& event) override;

 private:
  bool tty_;
  int every_;
  std::string last_stage_;
};

}  // namespace mg
