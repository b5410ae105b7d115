#include "triax/formats/AtomicFile.hpp"

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "triax/granular/Error.hpp"

namespace triax {

AtomicFile::AtomicFile(std::string path, bool overwrite) : path_(std::move(path)) {
  if (!overwrite && std::filesystem::exists(path_))
    throw InputError("'" + path_ + "' exists; pass --force to overwrite it");
  temp_ = path_ + ".tmp." + std::to_string(::getpid());
  out_.open(temp_, std::ios::out | std::ios::trunc);
  if (!out_) throw InputError("cannot write '" + temp_ + "'");
}

AtomicFile::~AtomicFile() {
  if (committed_) return;
  out_.close();
  std::remove(temp_.c_str());
}

void AtomicFile::commit() {
  out_.flush();
  const bool ok = static_cast<bool>(out_);
  out_.close();
  if (!ok || std::rename(temp_.c_str(), path_.c_str()) != 0) {
    std::remove(temp_.c_str());
    throw std::runtime_error("could not write '" + path_ + "'");
  }
  committed_ = true;
}

}  // namespace triax
