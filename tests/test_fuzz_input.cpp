// The scenario-file and campaign-file parsers under mutation: the shipped files with bytes
// flipped, deleted and inserted, lines duplicated, dropped and swapped, numbers made huge,
// NUL bytes and very long lines. Every mutated file goes to the CLI (`bounds --scenario F`,
// `campaign F --dry-run`) under a time limit; it must be taken (exit 0) or refused as bad
// input (exit 2, one printable line): never a crash, a signal, a hang, 1 or 3. The mutations
// come from a fixed seed of the project's own generator, so a failure is reproducible.
#include <seqalloc/random.hpp>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli_helpers.hpp"
#include "core/config/scenario_io.hpp"
#include "spawn.hpp"

using namespace seqalloc;
namespace fs = std::filesystem;

namespace {

// The test's fixed seed and size; SEQALLOC_FUZZ_SEED and SEQALLOC_FUZZ_PER_FILE explore others.
std::uint64_t setting(const char* name, std::uint64_t fallback) {
    const char* v = std::getenv(name);
    return v ? std::strtoull(v, nullptr, 10) : fallback;
}

std::string read(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

// Numbers at and beyond every range: overflows, underflows, signs, zeros.
const char* const kOddNumbers[] = {"1e308",
                                   "-1e308",
                                   "1e999",
                                   "1e-320",
                                   "9223372036854775807",
                                   "9223372036854775808",
                                   "-9223372036854775809",
                                   "18446744073709551616",
                                   "4294967296",
                                   "2147483648",
                                   "99999999999999999999999999",
                                   "0",
                                   "-0",
                                   "-1",
                                   "0.0000000000000000001",
                                   "100000000",
                                   "1000000000000",
                                   "0x7fffffff",
                                   "inf",
                                   "nan"};

class Mutator {
public:
    explicit Mutator(std::uint64_t seed) : rng_(seed) {}

    std::size_t below(std::size_t n) {
        return n == 0 ? 0 : static_cast<std::size_t>(rng_.below(n));
    }

    // One to three mutations of `text`; `what` gets their names, for the failure message.
    std::string mutate(std::string text, std::string& what) {
        const std::size_t n = 1 + below(3);
        for (std::size_t i = 0; i < n; ++i) text = once(std::move(text), what);
        return text;
    }

private:
    std::vector<std::string> lines(const std::string& t) {
        std::vector<std::string> out;
        std::size_t at = 0;
        while (at < t.size()) {
            const auto nl = t.find('\n', at);
            const std::size_t end = nl == std::string::npos ? t.size() : nl + 1;
            out.push_back(t.substr(at, end - at));
            at = end;
        }
        return out;
    }
    static std::string join(const std::vector<std::string>& ls) {
        std::string t;
        for (const auto& l : ls) t += l;
        return t;
    }
    char byte() { return static_cast<char>(rng_.below(256)); }

    // The start and length of a random number in `t` (a run of digits), or npos.
    std::pair<std::size_t, std::size_t> number_in(const std::string& t) {
        std::vector<std::pair<std::size_t, std::size_t>> all;
        for (std::size_t i = 0; i < t.size();) {
            if (t[i] < '0' || t[i] > '9') {
                ++i;
                continue;
            }
            const std::size_t b = i;
            while (i < t.size() && ((t[i] >= '0' && t[i] <= '9') || t[i] == '.')) ++i;
            all.emplace_back(b, i - b);
        }
        if (all.empty()) return {std::string::npos, 0};
        return all[below(all.size())];
    }

    static std::size_t next_line(const std::string& t, std::size_t at) {
        const auto nl = t.find('\n', at);
        return nl == std::string::npos ? t.size() : nl + 1;
    }

    // Bytes: flipped, replaced, deleted, inserted, NUL, cut short.
    std::string bytes(std::string t, std::size_t kind, std::string& what) {
        const std::size_t at = below(t.size() + 1);
        if (t.empty() && kind < 2) kind = 3;
        switch (kind) {
            case 0:
                what += " flip";
                t[std::min(at, t.size() - 1)] ^= static_cast<char>(1u << below(8));
                break;
            case 1:
                what += " byte";
                t[std::min(at, t.size() - 1)] = byte();
                break;
            case 2:
                what += " delete";
                t.erase(at, 1 + below(16));
                break;
            case 3: {
                what += " insert";
                std::string r(1 + below(32), '\0');
                for (char& c : r) c = byte();
                t.insert(at, r);
                break;
            }
            case 4:
                what += " nul";
                t.insert(at, 1, '\0');
                break;
            default:
                what += " truncate";
                t.resize(at);
                break;
        }
        return t;
    }

    // Lines: duplicated, dropped, swapped; a number made odd; a very long line; a key of the
    // tables with an odd value; a header or a line break.
    std::string lines_of(std::string t, std::size_t kind, std::string& what) {
        auto ls = lines(t);
        const auto pick = [&] { return static_cast<std::ptrdiff_t>(below(ls.size())); };
        const std::size_t at = next_line(t, below(t.size() + 1));
        const char* odd = kOddNumbers[below(std::size(kOddNumbers))];
        if (ls.size() < 2 && kind < 3) kind = 5;
        switch (kind) {
            case 0:
                what += " dup-line";
                ls.insert(ls.begin() + pick(), ls[static_cast<std::size_t>(pick())]);
                return join(ls);
            case 1:
                what += " drop-line";
                ls.erase(ls.begin() + pick());
                return join(ls);
            case 2:
                what += " swap-lines";
                std::swap(ls[static_cast<std::size_t>(pick())],
                          ls[static_cast<std::size_t>(pick())]);
                return join(ls);
            case 3: {
                const auto [b, len] = number_in(t);
                if (b == std::string::npos) break;
                what += " number";
                t.replace(b, len, odd);
                break;
            }
            case 4: {
                what += " long-line";
                const std::size_t n = 1000 + below(300'000);
                t.insert(at, (below(2) ? "robots = " + std::string(n, '9')
                                       : std::string(n, 'k') + " = 1") +
                                 "\n");
                break;
            }
            case 5: {
                what += " key";
                const auto& all = scenario_keys();
                t.insert(at, all[below(all.size())] + " = " + odd + "\n");
                break;
            }
            default:
                what += " header";
                t.insert(below(t.size() + 1), below(2) ? "\n[x]\n" : "\n");
                break;
        }
        return t;
    }

    std::string once(std::string t, std::string& what) {
        const std::size_t kind = below(13);
        return kind < 6 ? bytes(std::move(t), kind, what) : lines_of(std::move(t), kind - 6, what);
    }

    Rng rng_;
};

}  // namespace

TEST_CASE("fuzz: mutated scenario and campaign files are taken or refused, never crash or hang") {
    const fs::path src = fs::path(SEQALLOC_SOURCE_DIR) / "scenarios";
    const fs::path root = test::fresh_temp_dir("seqalloc-fuzz-input");
    for (const char* d : {"scenario", "campaign", "db", "capture"})
        fs::create_directories(root / d);
    // The campaign files name the cases by their file names, next to them.
    for (const char* c : {"case1.ini", "case2.ini", "case3.ini", "case4.ini"})
        fs::copy_file(src / c, root / "campaign" / c);

    Mutator m(setting("SEQALLOC_FUZZ_SEED", 20240611));
    const auto per_file = static_cast<int>(setting("SEQALLOC_FUZZ_PER_FILE", 100));
    std::vector<test::Invocation> calls;
    std::vector<std::string> described;
    for (const char* name :
         {"case1.ini", "case2.ini", "case3.ini", "case4.ini", "paper.ini", "loss.ini"}) {
        const std::string original = read(src / name);
        REQUIRE(!original.empty());
        const bool campaign = std::string(name) == "paper.ini" || std::string(name) == "loss.ini";
        for (int i = 0; i < per_file; ++i) {
            std::string what;
            const std::string text = m.mutate(original, what);
            const std::string file = fmt::format("{}_{}.ini", fs::path(name).stem().string(), i);
            const fs::path dir = root / (campaign ? "campaign" : "scenario");
            std::ofstream(dir / file, std::ios::binary) << text;
            described.push_back((dir / file).string() + ": " + name + " with" + what);
            if (campaign)
                calls.push_back(
                    {{"campaign", file, "--dry-run", "--db", (root / "db" / "x.db").string(), "-q"},
                     dir,
                     10});
            else
                calls.push_back({{"bounds", "--scenario", file}, dir, 10});
        }
    }
    REQUIRE(calls.size() >= 500);
    const auto results = test::run_all(test::seqalloc_exe(), calls, root / "capture", 4);
    std::size_t taken = 0, refused = 0;
    double slowest = 0;
    for (std::size_t i = 0; i < results.size(); ++i) {
        const test::Exit& r = results[i];
        INFO(described[i] << "\nexit " << r.code << ", signal " << r.signal
                          << "\nstderr: " << keys::escaped(r.err, 2000));
        CHECK(!r.timed_out());
        CHECK(r.signal == 0);
        CHECK((r.code == 0 || r.code == 2));
        if (r.code == 2) {
            CHECK(r.err.find('\n') == r.err.size() - 1);  // one line
            CHECK(keys::escaped(r.err.substr(0, r.err.size() - 1), 1 << 20) ==
                  r.err.substr(0, r.err.size() - 1));  // printable
        }
        taken += r.code == 0;
        refused += r.code == 2;
        slowest = std::max(slowest, r.seconds);
    }
    CHECK(fs::is_empty(root / "db"));  // a dry run writes nothing
    // The mutations reach both sides: some files stay valid, most are refused.
    CHECK(taken > 20);
    CHECK(refused > 200);
    WARN(results.size() << " mutations: " << taken << " taken, " << refused
                        << " refused; the slowest took " << slowest << " s");
    fs::remove_all(root);
}
