// The python plugin's rule for a folder it puts first on sys.path (plugins/python/
// trusted_folder.hpp): nobody else may write it, its package or a folder above it (a sticky
// world-writable one such as /tmp excepted); symbolic links are followed first.
#include <sys/stat.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "plugins/python/trusted_folder.hpp"

namespace fs = std::filesystem;
using seqalloc_python::untrusted_reason;

namespace {

// <temp>/python_path_<pid>/parent/site/seqalloc/__init__.py, every folder 0755.
struct Site {
    fs::path top = fs::temp_directory_path() / ("python_path_" + std::to_string(::getpid()));
    fs::path parent = top / "parent", site = parent / "site",
             init = site / "seqalloc" / "__init__.py";
    Site() {
        fs::remove_all(top);
        fs::create_directories(init.parent_path());
        std::ofstream(init) << "\n";
        for (const fs::path& p : {top, parent, site, init.parent_path()}) ::chmod(p.c_str(), 0755);
        ::chmod(init.c_str(), 0644);
    }
    ~Site() {
        std::error_code ec;
        fs::remove_all(top, ec);
    }
};

}  // namespace

TEST_CASE("a folder only this user or root can write goes on sys.path", "[python]") {
    const Site s;
    CHECK(untrusted_reason(s.site).empty());
    fs::create_directory_symlink(s.site, s.top / "link");
    CHECK(untrusted_reason(s.top / "link").empty());
    CHECK_THAT(untrusted_reason(s.top / "missing"), Catch::Contains("missing"));
}

TEST_CASE("a folder others can write does not go on sys.path", "[python]") {
    const Site s;
    SECTION("the folder itself, even with the sticky bit") {
        for (const mode_t m : {0777, 01777, 0757}) {
            ::chmod(s.site.c_str(), m);
            CHECK_THAT(untrusted_reason(s.site), Catch::Contains("is writable by every user"));
        }
    }
    SECTION("its seqalloc package, or a file in it") {
        ::chmod(s.init.parent_path().c_str(), 0777);
        CHECK_THAT(untrusted_reason(s.site), Catch::Contains(s.init.parent_path().string()));
        ::chmod(s.init.parent_path().c_str(), 0755);
        ::chmod(s.init.c_str(), 0666);
        CHECK_THAT(untrusted_reason(s.site), Catch::Contains("__init__.py is writable"));
    }
    SECTION("a folder above it, unless sticky; also reached through a symbolic link") {
        fs::create_directory_symlink(s.site, s.top / "link");
        ::chmod(s.parent.c_str(), 0777);
        CHECK_THAT(untrusted_reason(s.site), Catch::Contains(s.parent.string() + " is writable"));
        CHECK_THAT(untrusted_reason(s.top / "link"), Catch::Contains(s.parent.string()));
        ::chmod(s.parent.c_str(), 01777);
        CHECK(untrusted_reason(s.site).empty());
    }
    SECTION("a folder of another user (only root can make one here)") {
        if (::geteuid() != 0) return;
        REQUIRE(::chown(s.site.c_str(), 4321, 4321) == 0);
        CHECK_THAT(untrusted_reason(s.site), Catch::Contains("belongs to another user (uid 4321)"));
    }
}
