// File-system helpers for the data directory: durable renames, sizes,
// removal and hard-link copies, all reporting errors as Status.
#pragma once

#include <cstdint>
#include <string>

#include "core/engine/status.h"

namespace mg::server {

Status MakeDirs(const std::string& dir);
// fsyncs a file or directory so a rename or write survives a crash.
Status SyncPath(const std::string& path);
// fsyncs every file and folder under `root`, then `root` itself.
Status SyncTree(const std::string& root);
// Renames and fsyncs the parent directory.
Status DurableRename(const std::string& from, const std::string& to);
// Total bytes of regular files under `path` (0 when absent).
int64_t TreeBytes(const std::string& path);
void RemoveTree(const std::string& path);
// Copies a tree, hard-linking files where the file system allows it.
Status LinkOrCopyTree(const std::string& from, const std::string& to);
// A file name a client may use: no separators, not "." or "..".
bool IsPlainFileName(const std::string& name);

}  // namespace mg::server
