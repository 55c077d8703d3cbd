// The plugin ABI (seqalloc/plugin_abi.hpp): the descriptor's layout is frozen at version 1 (the
// offsets a plugin built with any earlier header has), and SEQALLOC_POLICY_PLUGIN fills it from a
// policy class. Included on its own first: the header brings what it needs.
#include "seqalloc/plugin_abi.hpp"

#include <catch2/catch.hpp>
#include <cstddef>
#include <stdexcept>
#include <string>

namespace {

class Probe final : public seqalloc::Policy {
public:
    static constexpr seqalloc::Option kOptions[] = {
        {.name = "n", .type = seqalloc::OptionType::integer, .fallback = "2", .lo = 1, .hi = 9},
        {.name = "fail", .type = seqalloc::OptionType::boolean, .fallback = "0"},
    };
    explicit Probe(const seqalloc::PolicyConfig& c) : n_(c.integer("n")) {
        if (c.boolean("fail")) throw std::runtime_error("refused by the probe");
    }
    void rank(const seqalloc::Observation&, seqalloc::ActionList& out) override {
        out.push_back({n_, false});
    }

private:
    int n_;
};

}  // namespace

SEQALLOC_POLICY_PLUGIN(Probe, "probe", "0.1")

TEST_CASE("the plugin descriptor keeps the layout of API version 1") {
    STATIC_REQUIRE(SEQALLOC_POLICY_API_VERSION == 1u);
    CHECK(std::string(SEQALLOC_POLICY_ENTRY) == "seqalloc_policy_entry_v1");
    STATIC_REQUIRE(SEQALLOC_POLICY_FEATURE_RANK_BATCH == 1ull);
    STATIC_REQUIRE(SEQALLOC_POLICY_FEATURE_VALUE == 2ull);
    STATIC_REQUIRE(SEQALLOC_POLICY_FEATURES == 3ull);
    if constexpr (sizeof(void*) == 8) {  // the offsets of LP64 (x86-64, AArch64)
        using D = seqalloc_policy_plugin_v1;
        STATIC_REQUIRE(offsetof(D, api_version) == 0);
        STATIC_REQUIRE(offsetof(D, struct_size) == 4);
        STATIC_REQUIRE(offsetof(D, name) == 8);
        STATIC_REQUIRE(offsetof(D, version) == 16);
        STATIC_REQUIRE(offsetof(D, create) == 24);
        STATIC_REQUIRE(offsetof(D, destroy) == 32);
        STATIC_REQUIRE(offsetof(D, trainer) == 40);
        STATIC_REQUIRE(offsetof(D, options) == 48);
        STATIC_REQUIRE(offsetof(D, option_count) == 56);
        STATIC_REQUIRE(offsetof(D, features) == 64);
        STATIC_REQUIRE(sizeof(D) == 72);
        using O = seqalloc::Option;  // the descriptor points to an array of these
        STATIC_REQUIRE(offsetof(O, name) == 0);
        STATIC_REQUIRE(offsetof(O, type) == 8);
        STATIC_REQUIRE(offsetof(O, fallback) == 16);
        STATIC_REQUIRE(offsetof(O, lo) == 24);
        STATIC_REQUIRE(offsetof(O, hi) == 32);
        STATIC_REQUIRE(offsetof(O, choices) == 40);
        STATIC_REQUIRE(offsetof(O, help) == 48);
        STATIC_REQUIRE(offsetof(O, flags) == 56);
        STATIC_REQUIRE(sizeof(O) == 64);
    }
}

TEST_CASE("SEQALLOC_POLICY_PLUGIN fills the descriptor from the policy class") {
    const seqalloc_policy_entry_fn entry = &seqalloc_policy_entry_v1;
    const seqalloc_policy_plugin_v1* d = entry();
    REQUIRE(d != nullptr);
    CHECK(d == entry());  // one descriptor per plugin
    CHECK(d->api_version == SEQALLOC_POLICY_API_VERSION);
    CHECK(d->struct_size == sizeof(seqalloc_policy_plugin_v1));
    CHECK(std::string(d->name) == "probe");
    CHECK(std::string(d->version) == "0.1");
    CHECK(d->trainer == nullptr);
    CHECK(d->options == Probe::kOptions);
    CHECK(d->option_count == 2);
    CHECK(d->features == SEQALLOC_POLICY_FEATURES);

    seqalloc::PolicyConfig config;
    seqalloc::fill_defaults({d->options, d->option_count}, config, seqalloc::kOptionRun);
    char err[64] = "untouched";
    seqalloc::Policy* p = d->create(&config, err, sizeof err);
    REQUIRE(p != nullptr);
    CHECK(std::string(err) == "untouched");
    d->destroy(p);

    // create never throws: the constructor's exception becomes the error text.
    const seqalloc::PolicyConfig failing{{{"n", "2"}, {"fail", "1"}}};
    CHECK(d->create(&failing, err, sizeof err) == nullptr);
    CHECK(std::string(err) == "refused by the probe");
    char small[8] = {};
    CHECK(d->create(&failing, small, sizeof small) == nullptr);
    CHECK(std::string(small) == "refused");  // cut to the buffer, terminated
}
