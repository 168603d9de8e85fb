#pragma once
// The exclusive claim of one `cocarry serve` on its data directory: flock(2) on
// DATA/lock, held while the object lives. The kernel drops it when the process ends in
// any way (kill -9 included), so a stale lock file never blocks a restart.

#include <string>

namespace cocarry::server {

class DataDirLock {
 public:
  /// Takes the lock without waiting. Throws std::runtime_error with a one-line reason
  /// (naming the directory and, when known, the pid of the holder) when another process
  /// holds it or the lock file cannot be opened. Precondition: data_dir exists.
  explicit DataDirLock(const std::string& data_dir);
  ~DataDirLock();
  DataDirLock(const DataDirLock&) = delete;
  DataDirLock& operator=(const DataDirLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace cocarry::server
