// tests/spawn.hpp — runs the seqalloc executable many times, without a shell, several at
// once and each under a time limit: for the tests that make hundreds of invocations (bad
// input, fuzzing), where a shell per call would cost more than the call.
#pragma once
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

namespace seqalloc::test {

struct Invocation {
    std::vector<std::string> args;  // after the executable's name
    std::filesystem::path cwd;
    unsigned timeout_s = 10;
    std::vector<std::string> env = {};  // "NAME=value" set in the child
    // RLIMIT_AS of the child (0: none): an input that makes it allocate past this ends it
    // (std::bad_alloc, exit 1) instead of exhausting the machine. Not under AddressSanitizer,
    // whose shadow memory alone is larger.
    std::uint64_t address_space = 0;
};

// Whether this build runs under AddressSanitizer (the executable under test was built alike).
#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kAddressSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
inline constexpr bool kAddressSanitizer = true;
#else
inline constexpr bool kAddressSanitizer = false;
#endif
#else
inline constexpr bool kAddressSanitizer = false;
#endif

struct Exit {
    int code = -1;   // the exit code, -1 when the process ended by a signal
    int signal = 0;  // the signal that ended it (SIGALRM: the time limit)
    std::string out, err;
    double seconds = 0;  // wall time
    bool timed_out() const { return signal == SIGALRM; }
};

namespace detail {
inline std::string slurp_file(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

// The child: its folder, stdout and stderr into files, the time limit (an alarm survives
// exec; its default action ends the process with SIGALRM), then the executable.
[[noreturn]] inline void exec_child(const std::string& exe, const Invocation& inv,
                                    const std::filesystem::path& out,
                                    const std::filesystem::path& err) {
    if (::chdir(inv.cwd.c_str()) != 0) ::_exit(126);
    const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int in = ::open("/dev/null", O_RDONLY);
    if (o < 0 || e < 0 || in < 0) ::_exit(126);
    ::dup2(in, 0);
    ::dup2(o, 1);
    ::dup2(e, 2);
    std::vector<char*> argv{const_cast<char*>(exe.c_str())};
    for (const auto& a : inv.args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    for (const auto& kv : inv.env) ::putenv(const_cast<char*>(kv.c_str()));
    if (inv.address_space > 0 && !kAddressSanitizer) {
        const rlimit limit{inv.address_space, inv.address_space};
        if (::setrlimit(RLIMIT_AS, &limit) != 0) ::_exit(126);
    }
    ::alarm(inv.timeout_s);
    ::execv(exe.c_str(), argv.data());
    ::_exit(127);
}
}  // namespace detail

// Runs every invocation of `exe`, at most `parallel` at a time; their output goes through
// files in `capture` (one pair per invocation). Results in the order of `all`.
inline std::vector<Exit> run_all(const std::string& exe, const std::vector<Invocation>& all,
                                 const std::filesystem::path& capture, int parallel) {
    using clock = std::chrono::steady_clock;
    std::vector<Exit> results(all.size());
    std::map<pid_t, std::pair<std::size_t, clock::time_point>> running;
    const auto file = [&](std::size_t i, const char* ext) {
        return capture / (std::to_string(i) + ext);
    };
    // The alarm ends a child that overruns its limit; one that survives it (a SIGALRM handler,
    // blocked signals) is killed 5 s later, so that no input can hang the suite.
    const auto reap = [&] {
        int status = 0;
        pid_t pid = 0;
        while ((pid = ::waitpid(-1, &status, WNOHANG)) == 0) {
            const auto now = clock::now();
            for (const auto& [child, slot] : running)
                if (now - slot.second > std::chrono::seconds(all[slot.first].timeout_s + 5))
                    ::kill(child, SIGKILL);
            ::usleep(2000);
        }
        if (pid <= 0) return;
        const auto it = running.find(pid);
        if (it == running.end()) return;
        const auto [i, start] = it->second;
        running.erase(it);
        Exit& r = results[i];
        r.seconds = std::chrono::duration<double>(clock::now() - start).count();
        r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        r.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
        r.out = detail::slurp_file(file(i, ".out"));
        r.err = detail::slurp_file(file(i, ".err"));
    };
    for (std::size_t i = 0; i < all.size(); ++i) {
        while (running.size() >= static_cast<std::size_t>(parallel)) reap();
        const pid_t pid = ::fork();
        if (pid == 0) detail::exec_child(exe, all[i], file(i, ".out"), file(i, ".err"));
        if (pid < 0) {
            results[i].err = "fork failed";
            continue;
        }
        running[pid] = {i, clock::now()};
    }
    while (!running.empty()) reap();
    return results;
}

}  // namespace seqalloc::test
