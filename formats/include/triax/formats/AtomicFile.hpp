#pragma once
// A file written under a temporary name and renamed into place by commit(): a reader never
// sees a half-written file under the final name. Without commit() the temporary is removed.
#include <fstream>
#include <string>

namespace triax {

class AtomicFile {
 public:
  // overwrite = false: throws InputError if the final file already exists.
  AtomicFile(std::string path, bool overwrite);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::ofstream& stream() { return out_; }
  void commit();  // throws std::runtime_error if writing or renaming failed

 private:
  std::string path_, temp_;
  std::ofstream out_;
  bool committed_ = false;
};

}  // namespace triax
