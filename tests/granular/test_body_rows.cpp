// The per-body schema (BodyRows.hpp): whatever moves bodies walks the StateFields of their rows,
// so a field is carried by its member and its line in that list alone.
#include <catch2/catch.hpp>

#include <algorithm>
#include <numeric>

#include "../../granular/src/ByteStream.hpp"
#include "../support/TestSystems.hpp"
#include "triax/granular/BodyRows.hpp"

using namespace triax;
using namespace triax::test;

namespace {

// Rows as a new feature would extend them: the store, the wall rows and one field of its own.
struct ProbeRows {
  BodyStore bodies;
  WallRows walls;
  std::vector<std::int32_t> tag;  // the field added: 7 * id + 1 in every row
};

std::int32_t tagOf(std::int64_t id) { return static_cast<std::int32_t>(7 * id + 1); }

// Whether every row's tag, wall displacement and wall bit still belong to its body.
bool rowsAgree(const ProbeRows& r) {
  for (std::size_t i = 0; i < r.bodies.size(); ++i) {
    const double id = static_cast<double>(r.bodies.id[i]);
    if (r.tag[i] != tagOf(r.bodies.id[i]) || r.walls.cylinder_history[i] != Vec3{id, 0.0, 0.0} ||
        r.walls.plane_histories[1][i] != Vec3{0.0, id, 0.0} || r.walls.plane_rolling[0][i] != Vec3{0.0, 0.0, id} ||
        r.walls.cylinder_rolling[i] != Vec3{-id, 0.0, 0.0} || r.walls.wall_touch[i] != (r.bodies.id[i] & 3))
      return false;
  }
  return true;
}

ProbeRows probeRows(std::size_t n) {
  ProbeRows r;
  r.walls.plane_histories.resize(2);
  r.walls.plane_rolling.resize(2);
  for (std::size_t i = 0; i < n; ++i) {
    const auto id = static_cast<std::int64_t>(10 + 3 * i);
    r.bodies.add(sphere(id, {0.0, 0.0, 1e-3 * static_cast<double>(i)}, 1e-4));
    r.tag.push_back(tagOf(id));
    r.walls.plane_histories[0].push_back({});
    r.walls.plane_histories[1].push_back({0.0, static_cast<double>(id), 0.0});
    r.walls.cylinder_history.push_back({static_cast<double>(id), 0.0, 0.0});
    r.walls.plane_rolling[0].push_back({0.0, 0.0, static_cast<double>(id)});
    r.walls.plane_rolling[1].push_back({});
    r.walls.cylinder_rolling.push_back({-static_cast<double>(id), 0.0, 0.0});
    r.walls.wall_touch.push_back(static_cast<std::uint16_t>(id & 3));
  }
  return r;
}

}  // namespace

template <>
struct triax::StateFields<ProbeRows> {
  static constexpr auto fields() {
    return std::tuple{StateField{"bodies", &ProbeRows::bodies}, StateField{"walls", &ProbeRows::walls},
                      StateField{"tag", &ProbeRows::tag}};
  }
};

TEST_CASE("A per-body field is carried by its member and its line in StateFields", "[rows]") {
  ProbeRows rows = probeRows(9);
  REQUIRE(hasRows(rows, 9));
  REQUIRE(rowsAgree(rows));

  SECTION("a re-sort") {
    const std::vector<std::uint32_t> order{4, 8, 0, 2, 7, 1, 6, 3, 5};
    permuteRows(rows, order);
    CHECK(rows.bodies.id[0] == 10 + 3 * 4);
    CHECK(rows.tag[1] == tagOf(10 + 3 * 8));
    CHECK(rowsAgree(rows));
  }
  SECTION("a cut to a window") {
    keepRows(rows, 2, 6);
    CHECK(hasRows(rows, 4));
    CHECK(rows.bodies.id.front() == 16);
    CHECK(rowsAgree(rows));
  }
  SECTION("rows to another process and back, and within one") {
    const std::vector<std::uint32_t> which{7, 1, 4};
    std::vector<std::byte> bytes;
    detail::ByteWriter out(bytes);
    detail::putRows(rows, which, out);
    ProbeRows sent;
    sent.walls.plane_histories.resize(2);  // sets of columns: the reader knows their count
    sent.walls.plane_rolling.resize(2);
    detail::ByteReader in(bytes);
    detail::getRows(sent, which.size(), in);
    CHECK(in.done());
    ProbeRows kept;
    appendRows(rows, which, kept);
    CHECK(hasRows(sent, 3));
    CHECK(sent.tag == std::vector<std::int32_t>{tagOf(31), tagOf(13), tagOf(22)});
    CHECK(rowsAgree(sent));
    CHECK(rowsAgree(kept));
    CHECK(sent.bodies == kept.bodies);
    CHECK(sent.walls == kept.walls);
  }
  SECTION("a new body: every column a row longer") {
    rows.bodies.add(sphere(99, {}, 1e-4));
    CHECK(hasRows(rows.bodies, 10));
    CHECK(rows.bodies.density.back() == kDensity);
    CHECK(rows.bodies.orientation.back() == Quaternion{});
    CHECK(rows.bodies.wrench.back() == Wrench{});
  }
  CHECK_FALSE(hasRows(rows, 8));
}

TEST_CASE("A per-body field the step never names stays with its body through re-sorts and a restart", "[rows][restart]") {
  // The density is read only when a body is added (its mass is kept): the step never names it.
  // Each grain gets one of its own, which must follow it wherever the neighbour search puts it.
  PackedSystem sys = lowerPacking(3e-3, 0.05);
  const auto probe = [](std::int64_t id) { return 2500.0 + static_cast<double>(id); };
  for (std::size_t i = 0; i < sys.bodies.size(); ++i) sys.bodies.density[i] = probe(sys.bodies.id[i]);
  const auto follows = [&](const BodyStore& b) {
    for (std::size_t i = 0; i < b.size(); ++i)
      if (b.density[i] != probe(b.id[i])) return false;
    return true;
  };
  Simulation sim(sys.model, sys.bodies, 2);
  REQUIRE(sim.bodies().id != sys.bodies.id);  // the first list re-sorted them
  sim.advance(600);
  CHECK(follows(sim.bodies()));
  const SimulationState saved = sim.state();
  CHECK(follows(saved.bodies));
  Simulation resumed(sys.model, saved, Membrane{}, 1);
  resumed.advance(400);
  sim.advance(400);
  CHECK(follows(resumed.bodies()));
  CHECK(resumed.bodies() == sim.bodies());
}
