// core/config/sha256.hpp — SHA-256 of strings and files through OpenSSL's EVP interface.
#pragma once
#include <string>
#include <string_view>

struct evp_md_ctx_st;

namespace seqalloc {
std::string sha256_hex(const std::string& data);
std::string sha256_file_hex(const std::string& path);  // throws std::runtime_error when unreadable

// The SHA-256 state after a common prefix, hashed once: hex(suffix) == sha256_hex(prefix +
// suffix) without hashing the prefix again. hex() may be called from several threads at once.
class Sha256Prefix {
public:
    explicit Sha256Prefix(std::string_view prefix);
    ~Sha256Prefix();
    Sha256Prefix(const Sha256Prefix&) = delete;
    Sha256Prefix& operator=(const Sha256Prefix&) = delete;
    std::string hex(std::string_view suffix) const;

private:
    evp_md_ctx_st* ctx_;
};
}  // namespace seqalloc
