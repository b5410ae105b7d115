#pragma once
// triax bench --contact-loop (ContactLoopBench.cpp).
#include <cstdint>

#include "triax/formats/PackingFile.hpp"

namespace triax::cli {

// Times `passes` passes of each contact loop over the packing's contact list and prints them.
void runContactLoop(const Packing& packing, std::int64_t passes);

}  // namespace triax::cli
