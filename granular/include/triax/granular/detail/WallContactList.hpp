#pragma once
// The grain-wall contacts of the last step with their tangential displacements, kept block by
// block of bodies (the body pass's blocks), each block's in wall order and then body order (the
// wall pass's order, WallContacts.hpp). The wall pass of a block reads its old contacts front to
// back while it appends the new ones:
// one compact, sequential stream instead of a cache line per contact in per-body arrays (those
// lines missed the cache at almost every wall contact). Internal to the granular library.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "triax/granular/Vec3.hpp"
#include "triax/granular/WallRows.hpp"

namespace triax::detail {

struct WallContact {
  Vec3 s;              // tangential displacement of the body relative to the wall [m]
  std::uint32_t body;  // storage index
  std::uint32_t wall;  // plane index; the cylinder is the plane count
  Vec3 rolling;        // rolling angle of the body relative to the wall [rad]
};

class WallContactList {
 public:
  // No contacts, for `bodies` bodies in blocks of `block_size`.
  void reset(std::size_t bodies, std::size_t block_size);

  // Block b's contacts of the last step, and the list its new contacts go to (empty it first);
  // commit(b) makes the new ones the last step's.
  const std::vector<WallContact>& last(std::size_t b) const { return last_[b]; }
  std::vector<WallContact>& next(std::size_t b) { return next_[b]; }
  void commit(std::size_t b) { last_[b].swap(next_[b]); }

  // The displacement and rolling angle of the body's contact with the wall, or zeros where it had none.
  const WallContact* find(std::size_t body, std::size_t wall) const;
  std::size_t size() const;

  // The per-body form (a saved state's, a migrating body's): per plane and for the cylinder a
  // displacement and a rolling angle per body, and per body a bit per wall it touched (bit w:
  // plane w, `cylinder_bit`: the cylinder).
  void fromPerBody(const WallRows& rows, std::uint16_t cylinder_bit);
  WallRows toPerBody(std::size_t planes, std::uint16_t cylinder_bit) const;

  // The bodies were reordered: new body k was old body order[k].
  void reorder(std::span<const std::uint32_t> order);

 private:
  bool before(const WallContact& a, const WallContact& b) const;  // by block, then wall, then body
  void sortAndDistribute(std::vector<WallContact> all);           // into the blocks, each in order

  std::size_t bodies_ = 0, block_size_ = 1;
  std::vector<std::vector<WallContact>> last_, next_;
};

}  // namespace triax::detail
