#pragma once
// One writer per output folder (docs/errors.md, "Decisions"): `run` and
// `sweep` hold an exclusive advisory lock (flock) on DIR/.cellfield.lock for as
// long as they write into DIR. A second writer is refused with a message naming
// the folder and the process that holds it. The kernel drops the lock when its
// process dies, however it dies, so a killed run never blocks the next one; the
// file itself stays (removing it would race with a process about to lock it).
#include <string>

namespace cellfield::io {

class FolderLock {
 public:
  // Creates `dir` if needed and locks it, or throws cellfield::Error (exit
  // code 2) naming the folder and the holder's pid; `what` names the command
  // for the holder's record ("run", "sweep").
  FolderLock(const std::string& dir, const std::string& what);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

  static constexpr const char* kFileName = ".cellfield.lock";

 private:
  int fd_ = -1;
};

}  // namespace cellfield::io
