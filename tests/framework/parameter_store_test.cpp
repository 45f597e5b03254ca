// ParameterStore: blocks by name, in insertion order, below and above the size at which the
// store also hashes its names (ParameterStore::kIndexedFrom, 32).

#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "pkmcal/framework/error.h"
#include "pkmcal/framework/parameter_block.h"

namespace pkmcal {
namespace {

TEST_CASE("ParameterStore finds every block by name, small and large stores alike",
          "[parameter_store]") {
  for (const int count : {1, 5, 31, 32, 33, 100}) {
    CAPTURE(count);
    ParameterStore store;
    std::vector<std::string> names;
    for (int k = 0; k < count; ++k) {
      names.push_back("block" + std::to_string(k));
      store.AddScalar(names.back(), 0.5 * k);
    }
    CHECK(store.Names() == names);
    for (int k = 0; k < count; ++k) {
      REQUIRE(store.Has(names[k]));
      CHECK(store.Get(names[k]).name == names[k]);
      CHECK(store.Get(names[k]).value[0] == 0.5 * k);
    }
    // Absent names: a prefix, a longer name, another name of the same length.
    CHECK_FALSE(store.Has("block"));
    CHECK_FALSE(store.Has("block0x"));
    CHECK_FALSE(store.Has(count < 10 ? "block9" : "blockZ"));
    CHECK_THROWS_AS(store.Get("absent"), Error);
    CHECK_THROWS_AS(store.AddScalar(names.back(), 1.0), Error);
    CHECK_THROWS_AS(store.AddScalar(names.front(), 1.0), Error);
    // Put: an existing block's value replaced, an absent one added at the end.
    store.Put({names.front(), Eigen::VectorXd::Constant(1, -3.0), nullptr, {}, {}});
    CHECK(store.Get(names.front()).value[0] == -3.0);
    store.Put({"extra", Eigen::VectorXd::Constant(1, 7.0), nullptr, {}, {}});
    CHECK(store.Names().back() == "extra");
    CHECK(store.Get("extra").value[0] == 7.0);
    // References stay valid as the store grows, and a copy holds equal, separate blocks.
    const ParameterBlock* first = &store.Get(names.front());
    for (int k = 0; k < 40; ++k) store.AddScalar("more" + std::to_string(k), k);
    CHECK(&store.Get(names.front()) == first);
    const auto copy = CopyStore(store);
    CHECK(copy->Names() == store.Names());
    copy->Get(names.front()).value[0] = 11.0;
    CHECK(store.Get(names.front()).value[0] == -3.0);
    CHECK(copy->Get("more39").value[0] == 39.0);
  }
}

}  // namespace
}  // namespace pkmcal
