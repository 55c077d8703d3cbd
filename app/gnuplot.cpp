#include "app/gnuplot.hpp"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <system_error>
#include <vector>

namespace seqalloc::cli {

namespace fs = std::filesystem;

std::optional<fs::path> find_program(std::string_view program) {
    const char* path = std::getenv("PATH");
    std::string_view rest = path ? path : "/usr/bin:/bin";
    while (true) {
        const auto colon = rest.find(':');
        const std::string_view dir = rest.substr(0, colon);
        if (!dir.empty() && dir.front() == '/') {  // relative entries would depend on the cwd
            const fs::path candidate = fs::path(dir) / program;
            if (::access(candidate.c_str(), X_OK) == 0 && !fs::is_directory(candidate))
                return candidate;
        }
        if (colon == std::string_view::npos) return std::nullopt;
        rest.remove_prefix(colon + 1);
    }
}

bool run_gnuplot(const fs::path& gnuplot, const fs::path& dir, const std::string& script) {
    const fs::path log = dir / (script + ".log");
    // Everything the child needs is prepared before fork: after it only async-signal-safe calls.
    const std::string prog = gnuplot.string(), dir_s = dir.string(), log_s = log.string();
    std::vector<char*> argv = {const_cast<char*>(prog.c_str()), const_cast<char*>(script.c_str()),
                               nullptr};
    const pid_t pid = ::fork();
    if (pid < 0) return false;
    if (pid == 0) {
        const int in = ::open("/dev/null", O_RDONLY);
        const int err = ::open(log_s.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (in < 0 || err < 0 || ::dup2(in, 0) < 0 || ::dup2(err, 2) < 0 ||
            ::chdir(dir_s.c_str()) != 0)
            ::_exit(127);
        ::execv(prog.c_str(), argv.data());
        ::_exit(127);
    }
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0)
        if (errno != EINTR) return false;
    const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    std::error_code ec;
    if (ok && fs::exists(log, ec) && fs::file_size(log, ec) == 0) fs::remove(log, ec);
    return ok;
}

std::string gp_string(std::string_view text) {
    std::string out = "'";
    for (const char ch : text) {
        const auto c = static_cast<unsigned char>(ch);
        if (c == '\'')
            out += "''";
        else if (c < 0x20 || c >= 0x7f || c == '`' || c == '@')
            out += '?';
        else
            out += ch;
    }
    return out + "'";
}

}  // namespace seqalloc::cli
